// ComputeReturns, the returns a value trace sets beside the critics' Q, against hand-computed
// values. The trace of a trained run is tested with the trainer (sac_trainer_test.cc).

#include "train/value_trace.h"

#include <gtest/gtest.h>

#include <vector>

namespace spirl::train {
namespace {

std::vector<TracedDecision> Decisions(std::vector<double> rewards, std::vector<double> kl,
                                      bool last_done) {
  std::vector<TracedDecision> out(rewards.size());
  for (size_t i = 0; i < rewards.size(); ++i) {
    out[i].reward = rewards[i];
    out[i].divergence = kl[i];
    out[i].done = last_done && i + 1 == rewards.size();
  }
  return out;
}

TEST(ValueTraceTest, ReturnsFollowTheSoftBellmanRecursionBackFromTheEnd) {
  std::vector<TracedDecision> d = Decisions({1, 2, 3}, {0.5, 4, 10}, true);
  ComputeReturns(d, /*gamma=*/0.5, /*alpha=*/2);
  EXPECT_DOUBLE_EQ(d[2].discounted_return, 3);
  EXPECT_DOUBLE_EQ(d[1].discounted_return, 2 + 0.5 * 3);
  EXPECT_DOUBLE_EQ(d[0].discounted_return, 1 + 0.5 * 3.5);
  // The divergence charged is the next decision's; the first decision's own is not.
  EXPECT_DOUBLE_EQ(d[2].soft_return, 3);
  EXPECT_DOUBLE_EQ(d[1].soft_return, 2 + 0.5 * (3 - 2 * 10));
  EXPECT_DOUBLE_EQ(d[0].soft_return, 1 + 0.5 * (d[1].soft_return - 2 * 4));
}

TEST(ValueTraceTest, ACutOffTraceEndsLikeATerminalOne) {
  std::vector<TracedDecision> cut = Decisions({1, 1}, {1, 1}, false);
  std::vector<TracedDecision> done = Decisions({1, 1}, {1, 1}, true);
  ComputeReturns(cut, 0.9, 0.1);
  ComputeReturns(done, 0.9, 0.1);
  EXPECT_DOUBLE_EQ(cut[0].soft_return, done[0].soft_return);
  EXPECT_DOUBLE_EQ(cut[0].discounted_return, 1.9);
}

TEST(ValueTraceTest, TraceOfNoEpisodesIsRefused) {
  ValueTraceOptions options;
  options.episodes = 0;
  EXPECT_EQ(TraceValues("/nonexistent", "", options).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace spirl::train
