#include "common/nn/gemm_blocking.h"

#include <Eigen/Core>
#include <cstdlib>
#include <string_view>

#include "common/status.h"

namespace spirl::nn {

std::optional<std::ptrdiff_t> GemmL1BytesFor(const char* value, std::string* error) {
  if (value == nullptr) return kGemmL1Bytes;
  const std::string_view text(value);
  std::ptrdiff_t bytes = 0;
  bool ok = !text.empty() && text.size() <= 9;
  for (char c : text) {
    ok = ok && c >= '0' && c <= '9';
    if (ok) bytes = bytes * 10 + (c - '0');
  }
  if (ok && bytes >= 4096 && bytes <= (16 << 20)) return bytes;
  *error = std::string(kGemmL1Variable) + "=\"" + std::string(text) +
           "\": not a whole number of bytes in [4096, 16777216]";
  return std::nullopt;
}

void ApplyFixedGemmBlocking() {
  std::string error;
  const std::optional<std::ptrdiff_t> l1 = GemmL1BytesFor(std::getenv(kGemmL1Variable), &error);
  SPIRL_CHECK(l1.has_value(), error);
  Eigen::setCpuCacheSizes(*l1, kGemmL2Bytes, kGemmL3Bytes);
}

bool FixGemmBlocking() {
  static const bool applied = [] {
    ApplyFixedGemmBlocking();
    return true;
  }();
  return applied;
}

namespace {
// Before main(), single-threaded: every product of the process sees the fixed sizes.
[[maybe_unused]] const bool kFixedAtStartup = FixGemmBlocking();
}  // namespace

}  // namespace spirl::nn
