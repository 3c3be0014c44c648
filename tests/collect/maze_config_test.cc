#include <gtest/gtest.h>

#include "collect/collect_config.h"
#include "common/config/text_config.h"
#include "env_spec/maze_env_config.h"
#include "envs/env_factory.h"

namespace spirl::collect {
namespace {

TEST(MazeEnvConfigTest, EmptyConfigGivesTheTargetTaskDefaults) {
  auto env = envs::MakeMazeEnv(proto::MazeEnvConfig());
  ASSERT_TRUE(env.ok()) << env.status().ToString();
  EXPECT_EQ((*env)->layout().rows(), 42);  // 40 x 40 inside the outer wall
  EXPECT_EQ((*env)->options().episode_length, 2000);
  EXPECT_EQ((*env)->options().goal_radius, 1.0);
  EXPECT_EQ((*env)->observation_spec().Find("walls")->size, 16);
}

TEST(MazeEnvConfigTest, ShippedEnvConfigsLoadAndMakeEnvironments) {
  for (const char* name : {"maze_target_env.pbtxt", "maze_demo_env.pbtxt"}) {
    auto config = config::LoadTextConfig<proto::MazeEnvConfig>(std::string(SPIRL_SOURCE_DIR) +
                                                               "/deploy/configs/" + name);
    ASSERT_TRUE(config.ok()) << config.status().ToString();
    EXPECT_TRUE(envs::MakeMazeEnv(*config).ok()) << name;
  }
}

TEST(MazeEnvConfigTest, RejectsBadValuesAndUnknownLayouts) {
  proto::MazeEnvConfig config;
  config.set_goal_radius(-1.0);
  EXPECT_EQ(envs::MazeEnvOptionsFromConfig(config).status().code(), StatusCode::kInvalidArgument);
  proto::MazeEnvConfig layout;
  layout.set_layout("no/such/layout.maze");
  EXPECT_EQ(envs::MakeMazeEnv(layout).status().code(), StatusCode::kNotFound);
}

TEST(MazeEnvConfigTest, BatchSharesOneModelAndLayoutAcrossEnvironments) {
  for (auto physics : {proto::MAZE_WALL_PHYSICS_LOCAL, proto::MAZE_WALL_PHYSICS_FULL}) {
    proto::MazeEnvConfig config;
    config.set_layout("demo");
    config.set_physics(physics);
    auto batch = envs::MakeMazeEnvBatch(config, 3);
    ASSERT_TRUE(batch.ok()) << batch.status().ToString();
    ASSERT_EQ((*batch)->size(), 3);
    const auto& a = static_cast<envs::MazeEnv&>((*batch)->env(0));
    const auto& c = static_cast<envs::MazeEnv&>((*batch)->env(2));
    EXPECT_EQ(a.model(), c.model());
    EXPECT_EQ(&a.layout(), &c.layout());
    EXPECT_NE(a.data(), c.data());
    (*batch)->ResetAll(1);
    (*batch)->Step(std::vector<float>(6, 0.5f));
  }
  EXPECT_EQ(envs::MakeMazeEnvBatch(proto::MazeEnvConfig(), 0).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(MazeCollectConfigTest, ShippedCollectConfigEqualsTheBuiltInDefaults) {
  auto config = config::LoadTextConfig<proto::MazeCollectConfig>(
      std::string(SPIRL_SOURCE_DIR) + "/deploy/configs/maze_collect.pbtxt");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  auto options = collect::CollectOptionsFromConfig(*config);
  ASSERT_TRUE(options.ok()) << options.status().ToString();
  const MazeCollectOptions defaults;
  const proto::MazeCollectConfig a =
      collect::CollectConfigFromOptions(*options, collect::CollectOutput(*config));
  const proto::MazeCollectConfig b =
      collect::CollectConfigFromOptions(defaults, "data/maze.spirlds");
  EXPECT_EQ(a.SerializeAsString(), b.SerializeAsString()) << config::PrintTextConfig(a);
}

TEST(MazeCollectConfigTest, RejectsInconsistentGoalDistances) {
  proto::MazeCollectConfig config;
  config.set_min_goal_distance(30);
  config.set_max_goal_distance(10);
  EXPECT_EQ(collect::CollectOptionsFromConfig(config).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace spirl::collect
