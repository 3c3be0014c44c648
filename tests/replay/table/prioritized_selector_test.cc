#include "replay/table/prioritized_selector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <vector>

#include "common/nn/random.h"

namespace spirl::replay {
namespace {

// Chi-square of observed counts against expected probabilities.
double ChiSquare(const std::map<Key, int>& counts, const std::map<Key, double>& probabilities,
                 int draws) {
  double chi2 = 0.0;
  for (const auto& [key, p] : probabilities) {
    const double expected = p * draws;
    const auto it = counts.find(key);
    const double observed = it == counts.end() ? 0.0 : it->second;
    chi2 += (observed - expected) * (observed - expected) / expected;
  }
  return chi2;
}

TEST(PrioritizedSelectorTest, ProbabilitiesArePriorityToTheAlphaOverTheirSum) {
  const double alpha = 0.6;
  PrioritizedSelector selector(alpha);
  const std::vector<double> priorities = {0.5, 1.0, 2.0, 4.0, 8.0};
  double sum = 0.0;
  for (double p : priorities) sum += std::pow(p, alpha);
  for (size_t i = 0; i < priorities.size(); ++i) {
    ASSERT_TRUE(selector.Insert(i + 1, priorities[i]).ok());
  }
  for (size_t i = 0; i < priorities.size(); ++i) {
    StatusOr<double> p = selector.Probability(i + 1);
    ASSERT_TRUE(p.ok());
    EXPECT_DOUBLE_EQ(*p, std::pow(priorities[i], alpha) / sum) << "key " << i + 1;
  }
  // Sample reports the same probability for what it chose.
  nn::Rng rng(1);
  for (int i = 0; i < 100; ++i) {
    const KeyWithProbability chosen = selector.Sample(&rng);
    EXPECT_DOUBLE_EQ(chosen.probability, *selector.Probability(chosen.key));
  }
}

TEST(PrioritizedSelectorTest, SampledFrequenciesFollowTheProbabilities) {
  PrioritizedSelector selector(1.0);
  std::map<Key, double> probabilities;
  const std::vector<double> priorities = {1.0, 2.0, 3.0, 4.0, 10.0};  // sum 20
  for (size_t i = 0; i < priorities.size(); ++i) {
    ASSERT_TRUE(selector.Insert(i + 1, priorities[i]).ok());
    probabilities[i + 1] = priorities[i] / 20.0;
  }
  nn::Rng rng(42);
  std::map<Key, int> counts;
  const int draws = 100000;
  for (int i = 0; i < draws; ++i) ++counts[selector.Sample(&rng).key];
  // 4 degrees of freedom: the 99.9% quantile is 18.47.
  EXPECT_LT(ChiSquare(counts, probabilities, draws), 18.47);
}

TEST(PrioritizedSelectorTest, ZeroPriorityKeysAreNeverSampled) {
  PrioritizedSelector selector(1.0);
  ASSERT_TRUE(selector.Insert(1, 0.0).ok());
  ASSERT_TRUE(selector.Insert(2, 1.0).ok());
  ASSERT_TRUE(selector.Insert(3, 0.0).ok());
  nn::Rng rng(2);
  for (int i = 0; i < 10000; ++i) {
    const KeyWithProbability chosen = selector.Sample(&rng);
    ASSERT_EQ(chosen.key, 2u);
    EXPECT_DOUBLE_EQ(chosen.probability, 1.0);
  }
}

TEST(PrioritizedSelectorTest, AllZeroPrioritiesFallBackToUniform) {
  PrioritizedSelector selector(1.0);
  for (Key key = 1; key <= 4; ++key) ASSERT_TRUE(selector.Insert(key, 0.0).ok());
  nn::Rng rng(3);
  std::map<Key, int> counts;
  for (int i = 0; i < 4000; ++i) {
    const KeyWithProbability chosen = selector.Sample(&rng);
    EXPECT_DOUBLE_EQ(chosen.probability, 0.25);
    ++counts[chosen.key];
  }
  EXPECT_EQ(counts.size(), 4u);
}

TEST(PrioritizedSelectorTest, AlphaZeroIsUniform) {
  PrioritizedSelector selector(0.0);
  ASSERT_TRUE(selector.Insert(1, 1.0).ok());
  ASSERT_TRUE(selector.Insert(2, 100.0).ok());
  EXPECT_DOUBLE_EQ(*selector.Probability(1), 0.5);
  EXPECT_DOUBLE_EQ(*selector.Probability(2), 0.5);
}

TEST(PrioritizedSelectorTest, UpdateChangesTheProbabilities) {
  PrioritizedSelector selector(1.0);
  ASSERT_TRUE(selector.Insert(1, 1.0).ok());
  ASSERT_TRUE(selector.Insert(2, 1.0).ok());
  EXPECT_DOUBLE_EQ(*selector.Probability(1), 0.5);
  ASSERT_TRUE(selector.Update(1, 3.0).ok());
  EXPECT_DOUBLE_EQ(*selector.Probability(1), 0.75);
  EXPECT_DOUBLE_EQ(*selector.Probability(2), 0.25);
  EXPECT_EQ(selector.Update(7, 1.0).code(), StatusCode::kNotFound);
  EXPECT_EQ(selector.Update(1, -2.0).code(), StatusCode::kInvalidArgument);
  EXPECT_DOUBLE_EQ(*selector.Probability(1), 0.75);  // unchanged by the rejected update
}

TEST(PrioritizedSelectorTest, DeleteKeepsTheOtherKeysAndTheirPriorities) {
  PrioritizedSelector selector(1.0);
  for (Key key = 1; key <= 5; ++key) ASSERT_TRUE(selector.Insert(key, key).ok());  // sum 15
  ASSERT_TRUE(selector.Delete(2).ok());  // the last key (5) moves into key 2's slot
  EXPECT_EQ(selector.size(), 4);
  EXPECT_EQ(selector.Probability(2).status().code(), StatusCode::kNotFound);
  for (Key key : {1, 3, 4, 5}) EXPECT_DOUBLE_EQ(*selector.Probability(key), key / 13.0);
  ASSERT_TRUE(selector.Delete(5).ok());
  ASSERT_TRUE(selector.Update(4, 0.0).ok());
  EXPECT_DOUBLE_EQ(*selector.Probability(3), 0.75);
  nn::Rng rng(4);
  for (int i = 0; i < 1000; ++i) {
    const Key key = selector.Sample(&rng).key;
    ASSERT_TRUE(key == 1 || key == 3) << key;
  }
  EXPECT_EQ(selector.Delete(5).code(), StatusCode::kNotFound);
}

TEST(PrioritizedSelectorTest, RejectsDuplicatesBadPrioritiesAndOverflowingWeights) {
  PrioritizedSelector selector(2.0);
  ASSERT_TRUE(selector.Insert(1, 1.0).ok());
  EXPECT_EQ(selector.Insert(1, 1.0).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(selector.Insert(2, std::nan("")).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(selector.Insert(2, 1e200).code(), StatusCode::kInvalidArgument);  // 1e400
  EXPECT_EQ(selector.size(), 1);
}

TEST(PrioritizedSelectorTest, ManyKeysSampleInProportionAfterChurn) {
  PrioritizedSelector selector(1.0);
  nn::Rng rng(9);
  for (Key key = 1; key <= 2000; ++key) ASSERT_TRUE(selector.Insert(key, 1.0).ok());
  for (Key key = 1; key <= 2000; key += 2) ASSERT_TRUE(selector.Delete(key).ok());
  // 1000 even keys remain; give key 2 the same mass as all the others together.
  ASSERT_TRUE(selector.Update(2, 999.0).ok());
  int hits = 0;
  const int draws = 20000;
  for (int i = 0; i < draws; ++i) {
    const Key key = selector.Sample(&rng).key;
    ASSERT_EQ(key % 2, 0u);
    hits += key == 2;
  }
  EXPECT_NEAR(static_cast<double>(hits) / draws, 0.5, 0.02);
}

}  // namespace
}  // namespace spirl::replay
