// PolicyEvaluation's summary statistics against values worked out by hand, and its episode
// seeds: fixed per (seed, episode, mode) and distinct across them.

#include "train/policy_evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace spirl::train {
namespace {

TEST(PolicyEvaluationTest, SummaryHasTheMeansStandardErrorsAndScoreCounts) {
  ModeEvaluation mode;
  // success 1, 0, 1, 1; returns 1, 2, 3, 6; scores 0, 2, 2, 3.
  const double returns[] = {1, 2, 3, 6}, scores[] = {0, 2, 2, 3};
  const bool successes[] = {true, false, true, true};
  for (int e = 0; e < 4; ++e) {
    mode.episodes.push_back(
        {.seed = 0, .success = successes[e], .ret = returns[e], .score = scores[e], .length = 1});
  }
  Summarize(&mode, /*has_score=*/true);
  // Sample variances: success 0.25, return (4 + 1 + 0 + 9) / 3, score (3.0625 + 3 * 0.0625 ...)
  // / 3.
  EXPECT_DOUBLE_EQ(mode.success_rate, 0.75);
  EXPECT_NEAR(mode.success_stderr, std::sqrt(0.25 / 4), 1e-12);
  EXPECT_DOUBLE_EQ(mode.mean_return, 3.0);
  EXPECT_NEAR(mode.return_stderr, std::sqrt(14.0 / 3.0 / 4.0), 1e-12);
  EXPECT_DOUBLE_EQ(mode.mean_score, 1.75);
  const double score_var = (1.75 * 1.75 + 2 * 0.25 * 0.25 + 1.25 * 1.25) / 3.0;
  EXPECT_NEAR(mode.score_stderr, std::sqrt(score_var / 4), 1e-12);
  const std::map<long, int> counts = {{0, 1}, {2, 2}, {3, 1}};
  EXPECT_EQ(mode.score_counts, counts);

  // Without a score: no counts; a single episode has no spread.
  ModeEvaluation one;
  one.episodes.push_back({.seed = 0, .success = true, .ret = 5, .score = 0, .length = 1});
  Summarize(&one, /*has_score=*/false);
  EXPECT_TRUE(one.score_counts.empty());
  EXPECT_DOUBLE_EQ(one.mean_return, 5.0);
  EXPECT_EQ(one.return_stderr, 0.0);
}

TEST(PolicyEvaluationTest, EpisodeSeedsAreFixedAndDistinct) {
  std::set<uint64_t> seen;
  for (uint64_t seed : {0u, 1u, 2u}) {
    for (int e = 0; e < 100; ++e) {
      for (bool stochastic : {false, true}) {
        EXPECT_EQ(EvaluationEpisodeSeed(seed, e, stochastic),
                  EvaluationEpisodeSeed(seed, e, stochastic));
        seen.insert(EvaluationEpisodeSeed(seed, e, stochastic));
      }
    }
  }
  EXPECT_EQ(seen.size(), 600u);
}

}  // namespace
}  // namespace spirl::train
