#include "collect/waypoint_controller.h"

#include <gtest/gtest.h>

#include <random>

#include "envs/builtin_layouts.h"
#include "envs/grid_distance.h"
#include "envs/maze_env.h"

namespace spirl::collect {
namespace {

TEST(WaypointControllerTest, DrivesTheBallToTheGoalOfTheDemoMaze) {
  auto layout = std::make_shared<const envs::MazeLayout>(*envs::BuiltinLayout("demo"));
  envs::MazeEnvOptions env_options;
  env_options.goal_radius = 0.5;
  auto env = envs::MazeEnv::Create(layout, env_options).value();
  WaypointController controller(*layout, *layout->goal(), {});
  EXPECT_EQ(controller.DistanceToGoal(*layout->start()),
            envs::GridDistances(*layout, *layout->start()).At(*layout->goal()));
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(1, obs);
  std::mt19937_64 rng(1);
  bool reached = false;
  int steps = 0;
  for (; steps < 600 && !reached; ++steps) {
    float action[2];
    controller.Act(env->x(), env->y(), env->vx(), env->vy(), rng, action);
    EXPECT_LE(std::abs(action[0]), 1.0f);
    reached = env->Step(action, obs).info.at_goal;
  }
  EXPECT_TRUE(reached);
  EXPECT_LT(steps, 400);
}

TEST(WaypointControllerTest, SolvesTheFortyByFortyTargetTaskWithinOneEpisode) {
  auto layout = std::make_shared<const envs::MazeLayout>(*envs::BuiltinLayout("target40"));
  auto env = envs::MazeEnv::Create(layout, {}).value();  // 2,000 steps, goal radius 1
  WaypointController controller(*layout, *layout->goal(), {});
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  std::mt19937_64 rng(0);
  envs::StepResult result;
  int first_reward_step = -1;
  while (!result.done) {
    float action[2];
    controller.Act(env->x(), env->y(), env->vx(), env->vy(), rng, action);
    result = env->Step(action, obs);
    if (result.reward > 0 && first_reward_step < 0) first_reward_step = result.info.step;
  }
  EXPECT_TRUE(result.info.success);
  EXPECT_GT(first_reward_step, 200);   // far apart: most of a dataset-length episode
  EXPECT_LT(first_reward_step, 1000);  // and well within the 2,000-step episode
}

TEST(WaypointControllerTest, ActionIsTheClippedPdLawWithoutNoise) {
  auto layout = envs::MazeLayout::Parse("#####\n#S.G#\n#####\n");
  ASSERT_TRUE(layout.ok());
  WaypointControllerOptions options;
  options.action_noise = 0.0;
  WaypointController controller(*layout, *layout->goal(), options);
  std::mt19937_64 rng(0);
  float action[2];
  // Ball at the start centre (1.5, 1.5) at rest: next waypoint (2.5, 1.5), 10 * 1 clips to 1.
  controller.Act(1.5, 1.5, 0.0, 0.0, rng, action);
  EXPECT_FLOAT_EQ(action[0], 1.0f);
  EXPECT_FLOAT_EQ(action[1], 0.0f);
  EXPECT_DOUBLE_EQ(controller.target_x(), 2.5);
  // Close to the waypoint and moving: 10 * 0.05 - 1 * 0.2 = 0.3 toward it in y.
  controller.Act(2.45, 1.45, 0.0, 0.2, rng, action);
  EXPECT_DOUBLE_EQ(controller.target_x(), 3.5);  // within 0.5 of (2.5, 1.5): next waypoint
  EXPECT_NEAR(action[1], 10 * 0.05 - 0.2, 1e-6);
  EXPECT_FLOAT_EQ(action[0], 1.0f);
}

}  // namespace
}  // namespace spirl::collect
