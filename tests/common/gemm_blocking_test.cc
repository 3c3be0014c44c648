// The fixed matrix-product blocking: why it is needed (Eigen's rounding follows the L1 size it
// is told) and that every process runs with the fixed sizes.

#include "common/nn/gemm_blocking.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <string>

#include "common/nn/random.h"
#include "common/nn/tensor.h"

namespace spirl::nn {
namespace {

// A product deep enough (700) that Eigen cuts its sums into depth blocks at the vector widths
// this project builds for (SSE, AVX2, AVX-512), at different places for a 32 and a 48 KiB L1.
Matrix DeepProduct() {
  Rng rng(7);
  const Matrix a = rng.NormalMatrix(64, 700), b = rng.NormalMatrix(700, 64);
  return a * b;
}

TEST(GemmBlockingTest, EveryProcessStartsWithTheFixedCacheSizes) {
  EXPECT_EQ(Eigen::l1CacheSize(), kGemmL1Bytes);
  EXPECT_EQ(Eigen::l2CacheSize(), kGemmL2Bytes);
  EXPECT_EQ(Eigen::l3CacheSize(), kGemmL3Bytes);
}

TEST(GemmBlockingTest, TheL1SizeEigenIsToldChangesTheRoundingAndTheFixRestoresIt) {
  const Matrix fixed = DeepProduct();
  Eigen::setCpuCacheSizes(48 << 10, kGemmL2Bytes, kGemmL3Bytes);  // e.g. an Intel Ice Lake core
  const Matrix other_machine = DeepProduct();
  ApplyFixedGemmBlocking();
  const Matrix restored = DeepProduct();
  EXPECT_EQ(Eigen::l1CacheSize(), kGemmL1Bytes);
  // The same sums, cut into blocks at other depths: equal to float tolerance, not bit for bit.
  EXPECT_TRUE(other_machine.isApprox(fixed, 1e-5f));
  EXPECT_GT((other_machine.array() != fixed.array()).count(), 0);
  EXPECT_EQ((restored.array() != fixed.array()).count(), 0);
}

TEST(GemmBlockingTest, TheL1OverrideTakesWholeByteCountsAndNamesABadValue) {
  std::string error;
  EXPECT_EQ(GemmL1BytesFor(nullptr, &error), kGemmL1Bytes);
  EXPECT_EQ(GemmL1BytesFor("49152", &error), 49152);
  for (const char* bad : {"", "48k", "-1", "1024", "99999999999", "4096 "}) {
    error.clear();
    EXPECT_FALSE(GemmL1BytesFor(bad, &error).has_value()) << bad;
    EXPECT_NE(error.find(kGemmL1Variable), std::string::npos) << error;
    EXPECT_NE(error.find(std::string("\"") + bad + "\""), std::string::npos) << error;
  }
}

}  // namespace
}  // namespace spirl::nn
