#include "common/malloc_tuning.h"

#include <malloc.h>

namespace spirl {

bool TuneMallocForNumerics() {
  static const bool applied = [] {
    // Both are needed: either alone still lets free() hand the packing buffers back.
    const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, 256 << 20) == 1;
    const bool trim_ok = mallopt(M_TRIM_THRESHOLD, 512 << 20) == 1;
    return mmap_ok && trim_ok;
  }();
  return applied;
}

bool TuneMallocForServing() {
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, 1 << 20) == 1;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, 8 << 20) == 1;
  return mmap_ok && trim_ok;
}

// Applied before main() in every binary that links spirl_common's numerics, so no caller can
// forget it; TuneMallocForNumerics() stays callable to make the dependency explicit.
namespace {
[[maybe_unused]] const bool kTunedAtStartup = TuneMallocForNumerics();
}  // namespace

}  // namespace spirl
