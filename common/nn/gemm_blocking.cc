#include "common/nn/gemm_blocking.h"

#include <Eigen/Core>

namespace spirl::nn {

void FixGemmBlocking() { Eigen::setCpuCacheSizes(kGemmL1Bytes, kGemmL2Bytes, kGemmL3Bytes); }

namespace {
// Before main(), single-threaded: every product of the process sees the fixed sizes.
[[maybe_unused]] const bool kFixedAtStartup = [] {
  FixGemmBlocking();
  return true;
}();
}  // namespace

}  // namespace spirl::nn
