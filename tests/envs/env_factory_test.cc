// The environment factory by domain (actor/envs/env_factory.h): each domain's task from a
// TrainConfig, clear refusals of unknown or contradictory configs, and the episode score.
#include "envs/env_factory.h"

#include <gtest/gtest.h>

#include <vector>

#include "env_spec/maze_env_config.h"
#include "envs/block_stack/block_stack_env.h"
#include "envs/env_factory.h"
#include "envs/maze_env.h"

namespace spirl::envs {
namespace {

proto::TrainConfig MazeTask() {
  proto::TrainConfig c;
  c.mutable_env()->set_layout("demo");
  return c;
}

proto::TrainConfig BlockTask(int blocks) {
  proto::TrainConfig c;
  c.mutable_block_stack()->set_num_blocks(static_cast<uint32_t>(blocks));
  c.mutable_block_stack()->set_episode_length(50);
  return c;
}

TEST(EnvFactoryTest, MakesTheMazeTaskExactlyAsMakeMazeEnvDoes) {
  auto env = MakeEnv(MazeTask());
  ASSERT_TRUE(env.ok()) << env.status().ToString();
  ASSERT_NE(dynamic_cast<MazeEnv*>(env->get()), nullptr);
  auto reference = MakeMazeEnv(MazeTask().env());
  ASSERT_TRUE(reference.ok());
  EXPECT_EQ((*env)->observation_spec().parts, (*reference)->observation_spec().parts);
  // Same episode from the same seed.
  std::vector<float> a((*env)->observation_spec().dim), b(a.size());
  (*env)->Reset(7, a);
  (*reference)->Reset(7, b);
  EXPECT_EQ(a, b);
}

TEST(EnvFactoryTest, MakesTheBlockStackTaskWhenBlockStackIsSet) {
  auto env = MakeEnv(BlockTask(3));
  ASSERT_TRUE(env.ok()) << env.status().ToString();
  auto* blocks = dynamic_cast<BlockStackEnv*>(env->get());
  ASSERT_NE(blocks, nullptr);
  EXPECT_EQ(blocks->num_blocks(), 3);
  EXPECT_EQ(blocks->options().episode_length, 50);
  EXPECT_EQ((*env)->observation_spec().dim, 8 + 3 * 3 + 2 * 3);  // view of all 3 blocks
  EXPECT_EQ((*env)->action_spec().dim, 3);
}

TEST(EnvFactoryTest, TheDomainNameAloneGivesTheElevenBlockTargetTask) {
  proto::TrainConfig c;
  c.set_domain("block_stack");
  auto env = MakeEnv(c);
  ASSERT_TRUE(env.ok()) << env.status().ToString();
  EXPECT_EQ((*env)->observation_spec().dim, 41 + 8);  // the paper's 41 + nearby_blocks
  EXPECT_EQ(dynamic_cast<BlockStackEnv*>(env->get())->options().episode_length, 1000);
}

TEST(EnvFactoryTest, RefusesAnUnknownDomainNamingIt) {
  proto::TrainConfig c;
  c.set_domain("toaster");
  auto env = MakeEnv(c);
  ASSERT_EQ(env.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(env.status().message().find("toaster"), std::string::npos) << env.status().ToString();
  EXPECT_NE(env.status().message().find("block_stack"), std::string::npos)
      << "should list the known domains";
}

TEST(EnvFactoryTest, RefusesAConfigWithBothTasks) {
  proto::TrainConfig c = BlockTask(3);
  c.mutable_env()->set_layout("demo");
  auto env = MakeEnv(c);
  ASSERT_EQ(env.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(env.status().message().find("env"), std::string::npos) << env.status().ToString();
}

TEST(EnvFactoryTest, RefusesABlockStackTaskUnderTheMazeDomain) {
  proto::TrainConfig c = BlockTask(3);
  c.set_domain("maze");
  auto env = MakeEnv(c);
  ASSERT_EQ(env.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(env.status().message().find("block_stack"), std::string::npos)
      << env.status().ToString();
}

TEST(EnvFactoryTest, RefusesABadBlockStackFieldNamingTheSection) {
  proto::TrainConfig c = BlockTask(65);  // the model has at most 64 blocks
  auto env = MakeEnv(c);
  ASSERT_EQ(env.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(env.status().message().find("num_blocks"), std::string::npos)
      << env.status().ToString();
  EXPECT_NE(env.status().message().find("block_stack"), std::string::npos)
      << env.status().ToString();
}

TEST(EnvFactoryTest, BatchesShareTheTaskAndHonourAutoReset) {
  auto batch = MakeEnvBatch(BlockTask(3), 3, /*auto_reset=*/false);
  ASSERT_TRUE(batch.ok()) << batch.status().ToString();
  EXPECT_EQ((*batch)->size(), 3);
  EXPECT_EQ((*batch)->observation_spec().dim, 17 + 2 * 3);  // 3 blocks, all in the local view
  // Without auto-reset, an episode's end leaves the env done: step one to its time limit.
  (*batch)->ResetAll(1);
  std::vector<float> hold(3 * 3, 0.0f);
  for (int t = 0; t < 50; ++t) (*batch)->Step(hold);
  EXPECT_TRUE((*batch)->results()[0].done);
  EXPECT_TRUE(dynamic_cast<BlockStackEnv&>((*batch)->env(0)).done());

  auto maze = MakeEnvBatch(MazeTask(), 2);
  ASSERT_TRUE(maze.ok()) << maze.status().ToString();
  EXPECT_EQ((*maze)->size(), 2);
}

TEST(EnvFactoryTest, RefusesAnEmptyBatch) {
  EXPECT_EQ(MakeEnvBatch(BlockTask(3), 0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeEnvBatch(MazeTask(), 0).status().code(), StatusCode::kInvalidArgument);
}

TEST(EnvFactoryTest, TheEpisodeScoreIsStackedBlocksForBlockStackingAndAbsentForTheMaze) {
  EXPECT_EQ(EpisodeScoreName(BlockTask(3)).value(), "stacked_blocks");
  EXPECT_EQ(EpisodeScoreName(MazeTask()).value(), "");

  proto::TrainConfig c;
  c.set_domain("block_stack");  // 11 blocks in a row: block 5 sits at y = 0
  auto env = MakeEnv(c).value();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  ASSERT_EQ(env->episode_score(), 0.0);
  auto& blocks = dynamic_cast<BlockStackEnv&>(*env);
  blocks.PlaceGripper(0.5, 0.5, 0.094);
  blocks.PlaceBlock(0, 0.0, 0.075);  // a tower of three: two blocks stacked on block 5
  blocks.PlaceBlock(1, 0.0, 0.125);
  const std::vector<float> hold = {0.0f, 0.0f, -1.0f};
  for (int t = 0; t < 10; ++t) env->Step(hold, obs);
  // Put there, not grasped: it does not count (the score is the grasp-gated height).
  EXPECT_EQ(env->episode_score(), 0.0);
  EXPECT_EQ(blocks.tower_state().stacked_blocks, 2);  // though it stands
  EXPECT_EQ(env->episode_score(), blocks.stacked_blocks());

  auto maze = MakeEnv(MazeTask()).value();
  EXPECT_FALSE(maze->episode_score().has_value());
}

}  // namespace
}  // namespace spirl::envs
