// EnvSpecFor (env_spec/env_spec.h) computes a task's observation and action specs from the
// config alone; these tests build the environment for the same configs and check that the
// two agree part by part, for every domain and the options that change the spec.
#include "env_spec/env_spec.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/config/text_config.h"
#include "common/nn/random.h"
#include "envs/env_factory.h"
#include "proto/sac.pb.h"

namespace spirl::envs {
namespace {

proto::TrainConfig Parse(const std::string& text) {
  auto c = config::ParseTextConfig<proto::TrainConfig>(text, "test");
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return c.ok() ? *c : proto::TrainConfig();
}

void ExpectSameSpecAsTheEnvironment(const std::string& text) {
  SCOPED_TRACE(text);
  const proto::TrainConfig config = Parse(text);
  StatusOr<EnvSpec> spec = EnvSpecFor(config);
  ASSERT_TRUE(spec.ok()) << spec.status().ToString();
  StatusOr<std::unique_ptr<Env>> env = MakeEnv(config);
  ASSERT_TRUE(env.ok()) << env.status().ToString();
  const ObsSpec& built = (*env)->observation_spec();
  EXPECT_EQ(spec->observation.dim, built.dim);
  EXPECT_EQ(spec->observation.ToString(), built.ToString());
  ASSERT_EQ(spec->observation.parts.size(), built.parts.size());
  for (size_t i = 0; i < built.parts.size(); ++i) {
    EXPECT_EQ(spec->observation.parts[i].name, built.parts[i].name);
    EXPECT_EQ(spec->observation.parts[i].offset, built.parts[i].offset);
    EXPECT_EQ(spec->observation.parts[i].size, built.parts[i].size);
  }
  EXPECT_EQ(spec->action.dim, (*env)->action_spec().dim);
  EXPECT_EQ(spec->action.low, (*env)->action_spec().low);
  EXPECT_EQ(spec->action.high, (*env)->action_spec().high);
}

TEST(EnvSpecTest, MazeSpecsMatchTheBuiltEnvironment) {
  ExpectSameSpecAsTheEnvironment(R"(skill_model: "s")");
  ExpectSameSpecAsTheEnvironment(R"(skill_model: "s" env { layout: "demo" num_wall_rays: 8 })");
  ExpectSameSpecAsTheEnvironment(
      R"(skill_model: "s" env { layout: "target40" physics: MAZE_WALL_PHYSICS_FULL })");
  ExpectSameSpecAsTheEnvironment(R"(skill_model: "s" env { layout: "demo" local_map_radius: 4 })");
}

TEST(EnvSpecTest, BlockStackingSpecsMatchTheBuiltEnvironment) {
  ExpectSameSpecAsTheEnvironment(R"(skill_model: "s" block_stack { })");
  ExpectSameSpecAsTheEnvironment(R"(skill_model: "s" block_stack { num_blocks: 3 })");
  // More viewed blocks than blocks: the view is cut to the blocks there are.
  ExpectSameSpecAsTheEnvironment(
      R"(skill_model: "s" block_stack { num_blocks: 2 nearby_blocks: 5 })");
  ExpectSameSpecAsTheEnvironment(
      R"(skill_model: "s" block_stack { num_blocks: 4 nearby_blocks: 0 })");
}

TEST(EnvSpecTest, KitchenSpecsMatchTheBuiltEnvironment) {
  ExpectSameSpecAsTheEnvironment(R"(skill_model: "s" kitchen { })");
  ExpectSameSpecAsTheEnvironment(R"(skill_model: "s" kitchen { observe_completion: false })");
}

// Random actions for `steps` steps (episodes restart): every reward, and every episode's sums
// of positive and of negative rewards, lie inside the spec's bounds.
void ExpectRewardsInsideTheBounds(const std::string& text, int steps) {
  SCOPED_TRACE(text);
  const proto::TrainConfig config = Parse(text);
  StatusOr<EnvSpec> spec = EnvSpecFor(config);
  ASSERT_TRUE(spec.ok()) << spec.status().ToString();
  StatusOr<std::unique_ptr<Env>> env = MakeEnv(config);
  ASSERT_TRUE(env.ok()) << env.status().ToString();
  const RewardBounds& r = spec->reward;
  std::vector<float> obs(static_cast<size_t>(spec->observation.dim));
  std::vector<float> action(static_cast<size_t>(spec->action.dim));
  nn::Rng rng(7);
  (*env)->Reset(1, obs);
  double gained = 0, lost = 0;
  for (int i = 0; i < steps; ++i) {
    for (float& a : action) a = rng.Uniform(-1.0f, 1.0f);
    const StepResult step = (*env)->Step(action, obs);
    ASSERT_GE(step.reward, r.step_min);
    ASSERT_LE(step.reward, r.step_max);
    (step.reward > 0 ? gained : lost) += step.reward;
    ASSERT_LE(gained, r.return_max);
    ASSERT_GE(lost, r.return_min);
    if (step.done) {
      (*env)->Reset(static_cast<uint64_t>(i + 2), obs);
      gained = lost = 0;
    }
  }
}

TEST(EnvSpecTest, RewardBoundsFollowTheTasksOptionsAndHoldInTheEnvironment) {
  StatusOr<EnvSpec> maze = EnvSpecFor(Parse(R"(skill_model: "s" env { episode_length: 500 })"));
  ASSERT_TRUE(maze.ok());
  EXPECT_EQ(maze->reward.step_min, 0.0f);
  EXPECT_EQ(maze->reward.step_max, 1.0f);
  EXPECT_EQ(maze->reward.return_max, 500.0f);
  StatusOr<EnvSpec> kitchen = EnvSpecFor(Parse(
      R"(skill_model: "s" kitchen { tasks: "microwave" tasks: "kettle" failure_penalty: -3 })"));
  ASSERT_TRUE(kitchen.ok()) << kitchen.status().ToString();
  EXPECT_EQ(kitchen->reward.return_max, 2.0f);
  EXPECT_EQ(kitchen->reward.step_max, 2.0f);
  EXPECT_EQ(kitchen->reward.return_min, -3.0f);
  StatusOr<EnvSpec> blocks = EnvSpecFor(Parse(R"(skill_model: "s" block_stack { num_blocks: 3 })"));
  ASSERT_TRUE(blocks.ok());
  EXPECT_NEAR(blocks->reward.step_max, 4.0f * 1.0625f * 3 + 2.0f * 3, 1e-4);
  EXPECT_EQ(blocks->reward.step_min, -10.0f);
  ExpectRewardsInsideTheBounds(R"(skill_model: "s" env { layout: "demo" episode_length: 300 })",
                               600);
  ExpectRewardsInsideTheBounds(R"(skill_model: "s" kitchen { })", 300);
  ExpectRewardsInsideTheBounds(R"(skill_model: "s" block_stack { num_blocks: 3 })", 300);
}

TEST(EnvSpecTest, ABadTaskOptionIsNamedAsMakeEnvNamesIt) {
  StatusOr<EnvSpec> spec = EnvSpecFor(Parse(R"(skill_model: "s" block_stack { num_blocks: 99 })"));
  ASSERT_FALSE(spec.ok());
  EXPECT_NE(spec.status().message().find("num_blocks"), std::string::npos)
      << spec.status().ToString();
  EXPECT_EQ(
      spec.status().ToString(),
      MakeEnv(Parse(R"(skill_model: "s" block_stack { num_blocks: 99 })")).status().ToString());
  StatusOr<EnvSpec> maze = EnvSpecFor(Parse(R"(skill_model: "s" env { goal_radius: -1 })"));
  ASSERT_FALSE(maze.ok());
  EXPECT_NE(maze.status().message().find("goal_radius"), std::string::npos);
}

}  // namespace
}  // namespace spirl::envs
