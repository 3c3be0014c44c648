// Rng's normal draws: NormalMatrix (block transform, vector math) gives the same floats as
// Normal() one at a time and leaves the stream where Normal() would; the draws are standard
// normal; a saved state resumes mid-pair.

#include "common/nn/random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "common/nn/box_muller.h"

namespace spirl::nn {
namespace {

TEST(RngTest, NormalMatrixGivesNormalsDrawsOneAtATime) {
  Rng block(5), scalar(5);
  long compared = 0;
  // Odd and even sizes, so the pair's second half is handed over both ways.
  for (int cols : {1, 2, 3, 7, 64, 129, 1000, 4097}) {
    const Matrix m = block.NormalMatrix(3, cols);
    for (Eigen::Index i = 0; i < m.size(); ++i, ++compared) {
      const float expected = static_cast<float>(scalar.Normal());
      ASSERT_EQ(m.data()[i], expected) << "cols " << cols << " element " << i;
    }
    // Between blocks, single draws continue the same stream.
    ASSERT_EQ(block.Normal(), scalar.Normal()) << cols;
    ASSERT_EQ(block.NextU64(), scalar.NextU64()) << cols;
  }
  EXPECT_GT(compared, 15000);
}

TEST(RngTest, NormalMatrixIsStandardNormal) {
  Rng rng(6);
  const Matrix m = rng.NormalMatrix(1000, 1000);
  const double mean = m.cast<double>().mean();
  const double var = (m.cast<double>().array() - mean).square().mean();
  const double fourth = (m.cast<double>().array() - mean).pow(4).mean();
  EXPECT_NEAR(mean, 0.0, 5e-3);  // standard error 1e-3
  EXPECT_NEAR(var, 1.0, 6e-3);   // standard error 1.4e-3
  EXPECT_NEAR(fourth, 3.0, 5e-2);
  const double below = (m.array() < -1.96f).cast<double>().mean();
  EXPECT_NEAR(below, 0.025, 1.5e-3);  // standard error 1.6e-4
}

TEST(RngTest, ASavedStateResumesMidPair) {
  Rng rng(7);
  rng.NormalMatrix(1, 3);  // leaves the third pair's second half cached
  Rng resumed;
  ASSERT_TRUE(resumed.LoadState(rng.SaveState()));
  const Matrix a = rng.NormalMatrix(2, 5), b = resumed.NormalMatrix(2, 5);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(float) * a.size()), 0);
}

TEST(BoxMullerTest, VectorAndScalarPathsAgreeWithLibm) {
  // 4-wide blocks plus a scalar tail; compared with libm in double.
  std::vector<double> u1, u2;
  Rng rng(8);
  for (int i = 0; i < 1003; ++i) {
    u1.push_back(1.0 - rng.Uniform01());  // in (0, 1]
    u2.push_back(rng.Uniform01());
  }
  u1[0] = 1.0;  // r = 0
  std::vector<double> c(u1.size()), s(u1.size());
  BoxMuller(u1.data(), u2.data(), c.data(), s.data(), u1.size());
  for (size_t i = 0; i < u1.size(); ++i) {
    const double r = std::sqrt(-2.0 * std::log(u1[i])), t = 2.0 * M_PI * u2[i];
    ASSERT_NEAR(c[i], r * std::cos(t), 1e-14 * (1 + r)) << i;
    ASSERT_NEAR(s[i], r * std::sin(t), 1e-14 * (1 + r)) << i;
  }
  EXPECT_EQ(c[0], 0.0);
}

}  // namespace
}  // namespace spirl::nn
