#include "replay/table/uniform_selector.h"

#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "common/nn/random.h"

namespace spirl::replay {
namespace {

// Pearson's chi-square statistic of observed counts against equal expected counts.
double ChiSquareUniform(const std::map<Key, int>& counts, int draws, int categories) {
  const double expected = static_cast<double>(draws) / categories;
  double chi2 = 0.0;
  int seen = 0;
  for (const auto& [key, count] : counts) {
    chi2 += (count - expected) * (count - expected) / expected;
    ++seen;
  }
  chi2 += (categories - seen) * expected;  // categories never drawn
  return chi2;
}

TEST(UniformSelectorTest, SamplesEveryKeyWithEqualFrequency) {
  UniformSelector selector;
  for (Key key = 1; key <= 10; ++key) ASSERT_TRUE(selector.Insert(key, key * 10.0).ok());
  nn::Rng rng(7);
  std::map<Key, int> counts;
  const int draws = 100000;
  for (int i = 0; i < draws; ++i) {
    const KeyWithProbability chosen = selector.Sample(&rng);
    EXPECT_DOUBLE_EQ(chosen.probability, 0.1);
    ++counts[chosen.key];
  }
  ASSERT_EQ(counts.size(), 10u);
  // 9 degrees of freedom: the 99.9% quantile is 27.88.
  EXPECT_LT(ChiSquareUniform(counts, draws, 10), 27.88);
}

TEST(UniformSelectorTest, DeletedKeysAreNeverSampledAndTheRestStayUniform) {
  UniformSelector selector;
  for (Key key = 1; key <= 8; ++key) ASSERT_TRUE(selector.Insert(key, 1.0).ok());
  // Delete the first, a middle and the last slot (exercises the swap-remove).
  ASSERT_TRUE(selector.Delete(1).ok());
  ASSERT_TRUE(selector.Delete(5).ok());
  ASSERT_TRUE(selector.Delete(8).ok());
  EXPECT_EQ(selector.size(), 5);
  nn::Rng rng(11);
  std::map<Key, int> counts;
  const int draws = 50000;
  for (int i = 0; i < draws; ++i) {
    const KeyWithProbability chosen = selector.Sample(&rng);
    EXPECT_DOUBLE_EQ(chosen.probability, 0.2);
    ++counts[chosen.key];
  }
  EXPECT_EQ(counts.count(1), 0u);
  EXPECT_EQ(counts.count(5), 0u);
  EXPECT_EQ(counts.count(8), 0u);
  ASSERT_EQ(counts.size(), 5u);
  // 4 degrees of freedom: the 99.9% quantile is 18.47.
  EXPECT_LT(ChiSquareUniform(counts, draws, 5), 18.47);
}

TEST(UniformSelectorTest, RejectsDuplicateAndUnknownKeysAndBadPriorities) {
  UniformSelector selector;
  ASSERT_TRUE(selector.Insert(3, 1.0).ok());
  EXPECT_EQ(selector.Insert(3, 1.0).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(selector.Insert(4, -1.0).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(selector.Delete(4).code(), StatusCode::kNotFound);
  EXPECT_EQ(selector.Update(4, 1.0).code(), StatusCode::kNotFound);
  EXPECT_TRUE(selector.Update(3, 2.0).ok());
  EXPECT_EQ(selector.size(), 1);
}

TEST(UniformSelectorTest, DeletingTheOnlyKeyThenReinsertingWorks) {
  UniformSelector selector;
  ASSERT_TRUE(selector.Insert(9, 1.0).ok());
  ASSERT_TRUE(selector.Delete(9).ok());
  EXPECT_EQ(selector.size(), 0);
  ASSERT_TRUE(selector.Insert(9, 1.0).ok());
  nn::Rng rng(1);
  EXPECT_EQ(selector.Sample(&rng).key, 9u);
  selector.Clear();
  EXPECT_EQ(selector.size(), 0);
}

TEST(UniformIndexTest, CoversTheWholeRangeWithoutBias) {
  nn::Rng rng(3);
  std::vector<int> counts(3, 0);
  const int draws = 30000;
  for (int i = 0; i < draws; ++i) {
    const uint64_t index = UniformIndex(&rng, 3);
    ASSERT_LT(index, 3u);
    ++counts[index];
  }
  // 2 degrees of freedom: the 99.9% quantile is 13.82.
  double chi2 = 0.0;
  for (int count : counts) chi2 += (count - 10000.0) * (count - 10000.0) / 10000.0;
  EXPECT_LT(chi2, 13.82);
  EXPECT_EQ(UniformIndex(&rng, 1), 0u);
}

}  // namespace
}  // namespace spirl::replay
