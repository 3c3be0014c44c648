#include "collect/collect_report.h"

#include <gtest/gtest.h>

namespace spirl::collect {
namespace {

TEST(CollectReportTest, MazeCountsAndSummaryHoldEveryCountInTheirFixedFormat) {
  MazeCollectSummary s;
  s.episodes = 30;
  s.steps = 4550;
  s.attempts = 32;
  s.reached_goal = 24;
  s.dropped_short = 2;
  s.layouts = 3;
  s.seconds = 1.234;
  MazeCollectOptions options;
  options.num_workers = 2;
  EXPECT_EQ(MazeProgressCounts(s, 60), "30/60 episodes  4550 steps  3 layouts  success 0.750");
  EXPECT_EQ(MazeSummaryJson("d/maze.spirlds", s, options, 456673),
            "{\"out\":\"d/maze.spirlds\",\"episodes\":30,\"steps\":4550,\"attempts\":32,"
            "\"reached_goal\":24,\"planner_success_rate\":0.7500,\"dropped_short\":2,"
            "\"layouts\":3,\"workers\":2,\"bytes\":456673,\"seconds\":1.23}");
}

TEST(CollectReportTest, BlockStackSummaryReportsTheTowerSuccessRate) {
  BlockStackCollectSummary s;
  s.episodes = 4;
  s.steps = 900;
  s.complete_plans = 3;
  s.towers_attempted = 8;
  s.towers_built = 6;
  s.towers_failed = 2;
  s.placements = 15;
  s.physics_failures = 1;
  s.seconds = 2.5;
  BlockStackCollectOptions options;
  options.policy.action_noise = 0.2;
  options.num_workers = 1;
  EXPECT_EQ(BlockStackProgressCounts(s), "4 episodes  900 steps  towers 0.750");
  EXPECT_EQ(BlockStackSummaryJson("bs.spirlds", s, options, 100),
            "{\"out\":\"bs.spirlds\",\"domain\":\"block_stack\",\"episodes\":4,\"steps\":900,"
            "\"mean_episode_length\":225.0,\"complete_plans\":3,\"towers_attempted\":8,"
            "\"towers_built\":6,\"towers_failed\":2,\"tower_success_rate\":0.7500,"
            "\"placements\":15,\"physics_failures\":1,\"action_noise\":0.2,\"workers\":1,"
            "\"bytes\":100,\"seconds\":2.50}");
}

TEST(CollectReportTest, KitchenSummaryReportsEachSubtaskInTheTargetOrder) {
  KitchenCollectSummary s;
  s.episodes = 2;
  s.steps = 301;
  s.complete_plans = 2;
  s.successful_plans = 1;
  s.subtasks.attempted = {2, 2, 1, 0};
  s.subtasks.succeeded = {2, 1, 1, 0};
  KitchenCollectOptions options;
  EXPECT_EQ(KitchenProgressCounts(s), "2 episodes  301 steps  subtasks 0.800");
  EXPECT_EQ(KitchenSummaryJson("k.spirlds", s, options, 7),
            "{\"out\":\"k.spirlds\",\"domain\":\"kitchen\",\"episodes\":2,\"steps\":301,"
            "\"mean_episode_length\":150.5,\"complete_plans\":2,\"successful_plans\":1,"
            "\"subtask_success_rate\":0.8000,\"subtasks\":{"
            "\"microwave\":{\"attempted\":2,\"succeeded\":2,\"rate\":1.0000},"
            "\"kettle\":{\"attempted\":2,\"succeeded\":1,\"rate\":0.5000},"
            "\"burner_knob\":{\"attempted\":1,\"succeeded\":1,\"rate\":1.0000},"
            "\"light_switch\":{\"attempted\":0,\"succeeded\":0,\"rate\":0.0000}},"
            "\"physics_failures\":0,\"action_noise\":0.1,\"workers\":2,\"bytes\":7,"
            "\"seconds\":0.00}");
}

}  // namespace
}  // namespace spirl::collect
