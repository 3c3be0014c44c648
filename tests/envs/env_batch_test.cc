#include "envs/env_batch.h"

#include <gtest/gtest.h>

#include "envs/builtin_layouts.h"
#include "envs/maze_env.h"
#include "envs/seeding.h"

namespace spirl::envs {
namespace {

std::vector<std::unique_ptr<Env>> MazeEnvs(int n, int episode_length) {
  auto layout = std::make_shared<const MazeLayout>(*BuiltinLayout("demo"));
  MazeEnvOptions options;
  options.episode_length = episode_length;
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < n; ++i) envs.push_back(MazeEnv::Create(layout, options).value());
  return envs;
}

TEST(EnvBatchTest, StepsEveryEnvironmentLikeStandaloneCopies) {
  EnvBatch batch(MazeEnvs(3, 100));
  auto singles = MazeEnvs(3, 100);
  const int dim = batch.observation_spec().dim;
  batch.ResetAll(11);
  std::vector<float> obs(dim);
  for (int i = 0; i < 3; ++i) singles[i]->Reset(DeriveSeed(DeriveSeed(11, i), 0), obs);
  for (int t = 0; t < 50; ++t) {
    std::vector<float> actions;
    for (int i = 0; i < 3; ++i) {
      actions.push_back(0.5f * (i - 1));
      actions.push_back(t % 7 < 3 ? 0.8f : -0.6f);
    }
    batch.Step(actions);
    for (int i = 0; i < 3; ++i) {
      const StepResult result =
          singles[i]->Step(std::span<const float>(actions).subspan(2 * i, 2), obs);
      ASSERT_EQ(std::vector<float>(batch.observation(i).begin(), batch.observation(i).end()), obs);
      ASSERT_EQ(batch.rewards()[i], result.reward);
    }
  }
  EXPECT_EQ(batch.observations().size(), static_cast<size_t>(3 * dim));
}

TEST(EnvBatchTest, AutoResetKeepsTheFinalObservationAndStartsTheNextEpisode) {
  EnvBatch batch(MazeEnvs(2, 5));
  batch.ResetAll(1);
  const std::vector<float> zero(4, 0.0f);
  for (int t = 0; t < 5; ++t) batch.Step(zero);
  EXPECT_TRUE(batch.results()[0].done);
  EXPECT_TRUE(batch.results()[1].done);
  EXPECT_EQ(batch.finished_episodes(), 2);
  // The new episode starts at the demo's start cell (1, 1) again.
  EXPECT_NEAR(batch.observation(0)[0], 1.5f, 0.11f);
  batch.Step(zero);  // stepping right after an automatic reset is allowed
  EXPECT_FALSE(batch.results()[0].done);
  EXPECT_EQ(batch.results()[0].info.step, 1);
}

TEST(EnvBatchTest, SameSeedGivesTheSameBatchTrajectory) {
  auto run = [](uint64_t seed) {
    EnvBatch batch(MazeEnvs(4, 30));
    batch.ResetAll(seed);
    std::vector<float> out;
    const std::vector<float> actions = {1, 0, 0, 1, -1, 0, 0, -1};
    for (int t = 0; t < 70; ++t) {
      batch.Step(actions);
      out.insert(out.end(), batch.observations().begin(), batch.observations().end());
    }
    return out;
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5), run(6));
}

TEST(ObsSelectorTest, GathersNamedPartsInTheRequestedOrder) {
  ObsSpec spec;
  spec.Add("position", 2);
  spec.Add("velocity", 2);
  spec.Add("walls", 3);
  auto selector = ObsSelector::Create(spec, {"walls", "position"});
  ASSERT_TRUE(selector.ok());
  EXPECT_EQ(selector->dim(), 5);
  EXPECT_EQ(selector->spec().ToString(), "walls:3,position:2");
  const std::vector<float> full = {1, 2, 3, 4, 5, 6, 7};
  std::vector<float> out(5);
  selector->Apply(full, out);
  EXPECT_EQ(out, (std::vector<float>{5, 6, 7, 1, 2}));
  auto all = ObsSelector::Create(spec, {});
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->dim(), 7);
}

TEST(ObsSelectorTest, RejectsAnUnknownPartByName) {
  ObsSpec spec;
  spec.Add("position", 2);
  auto selector = ObsSelector::Create(spec, {"image"});
  ASSERT_FALSE(selector.ok());
  EXPECT_EQ(selector.status().code(), StatusCode::kNotFound);
  EXPECT_NE(selector.status().message().find("image"), std::string::npos);
}

}  // namespace
}  // namespace spirl::envs
