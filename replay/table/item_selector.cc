#include "replay/table/item_selector.h"

#include <cmath>
#include <limits>

namespace spirl::replay {

Status ValidatePriority(double priority) {
  if (!std::isfinite(priority) || priority < 0.0) {
    return InvalidArgumentError("priority must be finite and >= 0, got " +
                                std::to_string(priority));
  }
  return OkStatus();
}

uint64_t UniformIndex(nn::Rng* rng, uint64_t n) {
  SPIRL_CHECK(n > 0, "UniformIndex needs n > 0");
  // Rejection sampling: accept only draws below the largest multiple of n, so every residue
  // is equally likely.
  const uint64_t limit =
      std::numeric_limits<uint64_t>::max() - std::numeric_limits<uint64_t>::max() % n;
  uint64_t x = rng->NextU64();
  while (x >= limit) x = rng->NextU64();
  return x % n;
}

}  // namespace spirl::replay
