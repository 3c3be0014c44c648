// CombineCritics (agent.policy_critic_pessimism): the value is mean(Q0, Q1) - k |Q0 - Q1| / 2,
// min(Q0, Q1) bit for bit at k = 1, and its weights are its derivatives in each critic's Q;
// for N critics (agent.num_critics) mean - k sd over them, with the same contract.

#include "learner/sac/critic_pessimism.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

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
    EXPECT_EQ(c.weights[0](0, j), q0(0, j) <= q1(0, j) ? 1.0f : 0.0f) << j;
    EXPECT_EQ(c.weights[0](0, j) + c.weights[1](0, j), 1.0f) << j;
  }
  EXPECT_EQ(c.weights[0](0, 3), 1.0f);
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
      EXPECT_NEAR(c.weights[0](0, j), (Closed(a + h, b, k) - Closed(a - h, b, k)) / (2 * h), 1e-6)
          << "k " << k << " column " << j;
      EXPECT_NEAR(c.weights[1](0, j), (Closed(a, b + h, k) - Closed(a, b - h, k)) / (2 * h), 1e-6)
          << "k " << k << " column " << j;
    }
  }
  // k = 0: the critics' mean.
  EXPECT_TRUE(CombineCritics(q0, q1, 0.0f).value.isApprox(nn::Matrix(0.5f * (q0 + q1)), 1e-6f));
}

// mean - k sd over N critics (population sd), in doubles.
double ClosedN(const std::vector<double>& q, double k) {
  double mean = 0;
  for (double v : q) mean += v / q.size();
  double variance = 0;
  for (double v : q) variance += (v - mean) * (v - mean) / q.size();
  return mean - k * std::sqrt(variance);
}

TEST(CriticPessimismTest, AnEnsemblesValueIsItsMeanLessKSdsAndTheWeightsItsDerivatives) {
  nn::Rng rng(3);
  for (int n : {3, 5, 10}) {
    std::vector<nn::Matrix> q;
    for (int i = 0; i < n; ++i) q.push_back(rng.NormalMatrix(1, 16) * 10.0f);
    for (float k : {0.0f, 1.0f, 3.0f}) {
      const PessimisticQ c = CombineCritics(q, k);
      ASSERT_EQ(static_cast<int>(c.weights.size()), n);
      for (int j = 0; j < 16; ++j) {
        std::vector<double> column;
        for (const nn::Matrix& qi : q) column.push_back(qi(0, j));
        const double expected = ClosedN(column, k);
        EXPECT_NEAR(c.value(0, j), expected, 1e-4 * (1.0 + std::abs(expected)))
            << "n " << n << " k " << k << " column " << j;
        double weight_sum = 0;
        for (int i = 0; i < n; ++i) {
          const double h = 1e-3;
          std::vector<double> up = column, down = column;
          up[i] += h;
          down[i] -= h;
          EXPECT_NEAR(c.weights[i](0, j), (ClosedN(up, k) - ClosedN(down, k)) / (2 * h), 1e-4)
              << "n " << n << " k " << k << " column " << j << " critic " << i;
          weight_sum += c.weights[i](0, j);
        }
        EXPECT_NEAR(weight_sum, 1.0, 1e-5);  // a shift of every critic shifts the value
      }
    }
  }
}

TEST(CriticPessimismTest, TwoCriticsGoThroughThePairsFunctionAndAgreeingCriticsWeighEqually) {
  nn::Rng rng(4);
  const std::vector<nn::Matrix> pair = {rng.NormalMatrix(1, 8), rng.NormalMatrix(1, 8)};
  for (float k : {0.0f, 1.0f, 2.5f}) {
    const PessimisticQ a = CombineCritics(pair, k), b = CombineCritics(pair[0], pair[1], k);
    EXPECT_EQ(a.value, b.value) << k;
    EXPECT_EQ(a.weights[0], b.weights[0]) << k;
    EXPECT_EQ(a.weights[1], b.weights[1]) << k;
  }
  nn::Matrix same(1, 4);
  same << 1.5f, -2.25f, 0.0f, 8.0f;  // sums of these are exact in floats
  const PessimisticQ c = CombineCritics(std::vector<nn::Matrix>{same, same, same, same}, 3.0f);
  EXPECT_EQ(c.value, same);
  for (const nn::Matrix& w : c.weights) EXPECT_EQ(w, nn::Matrix::Constant(1, 4, 0.25f));
}

}  // namespace
}  // namespace spirl::learner
