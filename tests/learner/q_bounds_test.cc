// The Q range a task's rewards allow (learner/sac/q_bounds.h) and the monitor that watches the
// critics against it (learner/sac/q_health_monitor.h).

#include "learner/sac/q_bounds.h"

#include <gtest/gtest.h>

#include <cmath>

#include "learner/sac/q_health_monitor.h"

namespace spirl::learner {
namespace {

TEST(QBoundsTest, TheEpisodesBestReturnOrTheDiscountedStepBoundWhicheverIsTighter) {
  // Kitchen-like: 4 subtasks worth 1 each, a -1 failure; 10-step skills, gamma 0.99.
  const QBounds kitchen = QBoundsFromRewards({-1.0f, 4.0f, -1.0f, 4.0f}, 0.99f, 10);
  EXPECT_FLOAT_EQ(kitchen.high, 4.0f);
  EXPECT_FLOAT_EQ(kitchen.low, -1.0f);
  // Maze-like: 0/1 per step over 2,000 steps: 10 x 1 / (1 - 0.99) = 1,000 < 2,000.
  const QBounds maze = QBoundsFromRewards({0.0f, 1.0f, 0.0f, 2000.0f}, 0.99f, 10);
  EXPECT_NEAR(maze.high, 1000.0f, 1e-2);
  EXPECT_FLOAT_EQ(maze.low, 0.0f);
  // Unknown rewards: unbounded.
  const QBounds unknown = QBoundsFromRewards(envs::RewardBounds{}, 0.99f, 1);
  EXPECT_FALSE(unknown.bounded());
  EXPECT_TRUE(maze.bounded());
}

TEST(QBoundsTest, ExplicitBoundsInTheConfigWin) {
  proto::SacAgentConfig c;
  c.set_q_max(2.5f);
  const QBounds b = ResolveQBounds(c, QBounds{-1.0f, 4.0f});
  EXPECT_FLOAT_EQ(b.high, 2.5f);
  EXPECT_FLOAT_EQ(b.low, -1.0f);
  EXPECT_EQ(ToString(b), "[-1, 2.5]");
}

TEST(QBoundsTest, OutOfBoundsMeansBeyondHalfTheWidthAndNonFiniteIsAlwaysOut) {
  const QBounds b{-1.0f, 4.0f};  // margin 2.5
  EXPECT_DOUBLE_EQ(b.margin(), 2.5);
  EXPECT_FALSE(b.Excludes(-0.5, 3.9, -2.0, 4.0));
  EXPECT_FALSE(b.Excludes(-0.5, 5.8, -2.0, 4.0));  // a healthy critic's overshoot
  EXPECT_TRUE(b.Excludes(-0.5, 6.6, -2.0, 4.0));
  EXPECT_TRUE(b.Excludes(-4.6, 3.9, -2.0, 4.0));
  EXPECT_FALSE(b.Excludes(-4.4, 3.9, -2.0, 4.0));
  EXPECT_TRUE(b.Excludes(std::nan(""), 1.0, -2.0, 4.0));
  EXPECT_TRUE(b.Excludes(0.0, INFINITY, -2.0, 4.0));
}

}  // namespace
}  // namespace spirl::learner
