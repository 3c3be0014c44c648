// EnvSpecFor (env_spec/env_spec.h) computes a task's observation and action specs from the
// config alone; these tests build the environment for the same configs and check that the
// two agree part by part, for every domain and the options that change the spec.
#include "env_spec/env_spec.h"

#include <gtest/gtest.h>

#include <string>

#include "common/config/text_config.h"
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
