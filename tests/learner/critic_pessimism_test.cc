// CombineCritics (agent.policy_critic_pessimism): the value is mean(Q0, Q1) - k |Q0 - Q1| / 2,
// min(Q0, Q1) bit for bit at k = 1, and its weights are its derivatives in each critic's Q.

#include "learner/sac/critic_pessimism.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/nn/random.h"

namespace spirl::learner {
namespace {

double Closed(double q0, double q1, double k) {
  return 0.5 * (q0 + q1) - 0.5 * k * std::abs(q0 - q1);
}

TEST(CriticPessimismTest, PessimismOneIsTheSmallerCriticBitForBit) {
  nn::Rng rng(1);
  nn::Matrix q0 = rng.NormalMatrix(1, 64) * 100.0f, q1 = rng.NormalMatrix(1, 64) * 100.0f;
  q1(0, 3) = q0(0, 3);  // a tie goes to Q0
  const PessimisticQ c = CombineCritics(q0, q1, 1.0f);
  EXPECT_EQ(c.value, nn::Matrix(q0.cwiseMin(q1)));
  for (int j = 0; j < 64; ++j) {
    EXPECT_EQ(c.weight0(0, j), q0(0, j) <= q1(0, j) ? 1.0f : 0.0f) << j;
    EXPECT_EQ(c.weight0(0, j) + c.weight1(0, j), 1.0f) << j;
  }
  EXPECT_EQ(c.weight0(0, 3), 1.0f);
}

TEST(CriticPessimismTest, TheValueIsTheClosedFormAndTheWeightsItsDerivatives) {
  nn::Rng rng(2);
  const nn::Matrix q0 = rng.NormalMatrix(1, 32) * 10.0f, q1 = rng.NormalMatrix(1, 32) * 10.0f;
  for (float k : {0.0f, 0.5f, 3.0f, 10.0f}) {
    const PessimisticQ c = CombineCritics(q0, q1, k);
    for (int j = 0; j < 32; ++j) {
      const double a = q0(0, j), b = q1(0, j);
      EXPECT_NEAR(c.value(0, j), Closed(a, b, k), 1e-4 * (1.0 + std::abs(Closed(a, b, k))))
          << "k " << k << " column " << j;
      if (std::abs(a - b) < 1e-2) continue;  // the kink: no derivative there
      const double h = 1e-3;
      EXPECT_NEAR(c.weight0(0, j), (Closed(a + h, b, k) - Closed(a - h, b, k)) / (2 * h), 1e-6)
          << "k " << k << " column " << j;
      EXPECT_NEAR(c.weight1(0, j), (Closed(a, b + h, k) - Closed(a, b - h, k)) / (2 * h), 1e-6)
          << "k " << k << " column " << j;
    }
  }
  // k = 0: the critics' mean.
  EXPECT_TRUE(CombineCritics(q0, q1, 0.0f).value.isApprox(nn::Matrix(0.5f * (q0 + q1)), 1e-6f));
}

}  // namespace
}  // namespace spirl::learner
