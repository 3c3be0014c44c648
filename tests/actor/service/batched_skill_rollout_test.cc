// BatchedSkillRollout on the real demo maze with random-initialised (small) models: the
// transitions' layout and done semantics, and equality with a per-environment
// SkillExecutor loop (the in-process trainer's way) on the same seeds.

#include "actor/service/batched_skill_rollout.h"

#include <gtest/gtest.h>

#include <map>

#include "common/config/config_errors.h"
#include "common/config/train_config.h"
#include "common/model/skill_executor.h"
#include "common/model/skill_model_config.h"
#include "env_spec/maze_env_config.h"
#include "envs/env_factory.h"

namespace spirl::actor {
namespace {

constexpr float kTolerance = 1e-4f;

proto::MazeEnvConfig DemoMaze(int episode_length) {
  proto::MazeEnvConfig c;
  c.set_layout("demo");
  c.set_episode_length(episode_length);
  return c;
}

struct Models {
  std::unique_ptr<model::SkillModel> skill;  // null for flat
  std::unique_ptr<model::PolicyNet> policy;
};

Models MakeModels(const ObsSpec& spec, proto::SkillModelConfig::Decoder decoder,
                  bool flat = false) {
  Models m;
  config::ConfigErrors errors;
  proto::SacAgentConfig agent;
  nn::Rng rng(17);
  if (flat) {
    agent.set_method(proto::FLAT_SAC);
    config::ResolveSacAgentConfig(&agent, errors);
    m.policy = model::PolicyNet::Create(agent, spec, 2, nullptr, &rng).value();
    return m;
  }
  proto::SkillModelConfig c;
  c.set_decoder(decoder);
  c.set_hidden(32);
  c.set_prior_layers(3);
  c.set_closed_loop_layers(2);
  model::ResolveSkillModelConfig(&c, "maze", errors);
  const int decoder_dim = decoder == proto::SkillModelConfig::CLOSED_LOOP ? spec.dim : 0;
  m.skill = std::make_unique<model::SkillModel>(
      c,
      model::SkillModelDims{
          .action_dim = 2, .prior_input_dim = 18, .decoder_state_dim = decoder_dim},
      &rng);
  config::ResolveSacAgentConfig(&agent, errors);
  m.policy = model::PolicyNet::Create(agent, spec, 10, &m.skill->config(), &rng).value();
  return m;
}

std::unique_ptr<BatchedSkillRollout> MakeRollout(const Models& m, int n, int episode_length,
                                                 RolloutOptions options) {
  auto envs = BatchedSkillRollout::MakeEnvs(DemoMaze(episode_length), n).value();
  return BatchedSkillRollout::Create(std::move(envs), m.policy.get(), m.skill.get(), options)
      .value();
}

ObsSpec Spec() { return envs::MakeMazeEnv(DemoMaze(10)).value()->observation_spec(); }

std::span<const float> Row(const std::vector<float>& v, int i, int width) {
  return std::span<const float>(v).subspan(static_cast<size_t>(i) * width, width);
}

void ExpectNear(std::span<const float> a, std::span<const float> b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t k = 0; k < a.size(); ++k)
    ASSERT_NEAR(a[k], b[k], kTolerance) << what << " [" << k << "]";
}

TEST(BatchedSkillRolloutTest, TransitionsHaveTheInsertLayoutStepsAndDoneAtTheTimeLimit) {
  const ObsSpec spec = Spec();
  Models m = MakeModels(spec, proto::SkillModelConfig::OPEN_LOOP);
  auto rollout = MakeRollout(m, 3, /*episode_length=*/25, {.seed = 5, .stream = 1});
  TransitionBlock block(rollout->obs_dim(), rollout->action_dim());
  for (int t = 0; t < 50; ++t) rollout->Step(/*policy_version=*/7, &block);
  // Per env and episode: skills of 10, 10 and 5 steps (the time limit cuts the third).
  ASSERT_EQ(block.size(), 3 * 2 * 3);
  EXPECT_EQ(block.obs.size(), static_cast<size_t>(block.size() * spec.dim));
  EXPECT_EQ(block.next_obs.size(), block.obs.size());
  EXPECT_EQ(block.action.size(), static_cast<size_t>(block.size() * 10));
  EXPECT_EQ(rollout->env_steps(), 150);
  EXPECT_EQ(rollout->episodes(), 6);
  std::map<int, std::vector<int>> by_env;
  for (int i = 0; i < block.size(); ++i) by_env[block.env[i]].push_back(i);
  ASSERT_EQ(by_env.size(), 3u);
  for (const auto& [env, rows] : by_env) {
    std::vector<uint32_t> steps;
    std::vector<float> done;
    for (int i : rows) {
      steps.push_back(block.env_steps[i]);
      done.push_back(block.done[i]);
      EXPECT_EQ(block.policy_version[i], 7u);
      for (int k = 0; k < 10; ++k)
        EXPECT_LE(std::abs(block.action[i * 10 + k]), 2.0f);  // skill_scale * tanh
    }
    EXPECT_EQ(steps, (std::vector<uint32_t>{10, 10, 5, 10, 10, 5}));
    EXPECT_EQ(done, (std::vector<float>{0, 0, 1, 0, 0, 1}));
    // Within an episode the next skill starts where the last one ended; after a reset it
    // does not.
    for (size_t j = 0; j + 1 < rows.size(); ++j) {
      const auto next = Row(block.next_obs, rows[j], spec.dim);
      const auto start = Row(block.obs, rows[j + 1], spec.dim);
      const bool same = std::equal(next.begin(), next.end(), start.begin());
      EXPECT_EQ(same, block.done[rows[j]] == 0.0f) << "env " << env << " transition " << j;
    }
  }
  proto::InsertBatch batch = block.TakeBatch(4);
  EXPECT_EQ(batch.count(), 4u);
  EXPECT_EQ(batch.obs_size(), 4 * spec.dim);
  EXPECT_EQ(batch.env_steps_size(), 4);
  EXPECT_EQ(block.size(), 14);
}

// Replays each env's transitions with a standalone env + SkillExecutor (SacTrainer's way).
void ExpectMatchesPerEnvExecutor(proto::SkillModelConfig::Decoder decoder) {
  const ObsSpec spec = Spec();
  Models m = MakeModels(spec, decoder);
  const RolloutOptions options{.seed = 11, .stream = 2, .deterministic = true};
  const int n = 4, length = 25;
  auto rollout = MakeRollout(m, n, length, options);
  TransitionBlock block(rollout->obs_dim(), rollout->action_dim());
  for (int t = 0; t < 60; ++t) rollout->Step(1, &block);
  auto executor = model::SkillExecutor::Create(m.skill.get(), spec).value();
  for (int env = 0; env < n; ++env) {
    auto reference = envs::MakeMazeEnv(DemoMaze(length)).value();
    std::vector<float> obs(spec.dim);
    uint64_t episode = 0;
    reference->Reset(BatchedSkillRollout::EpisodeSeed(options.seed, options.stream, env, episode),
                     obs);
    int checked = 0;
    for (int i = 0; i < block.size(); ++i) {
      if (block.env[i] != env) continue;
      ExpectNear(Row(block.obs, i, spec.dim), obs, "start obs");
      const nn::Vector z = m.policy->Act(obs, nullptr, /*deterministic=*/true);
      ExpectNear(Row(block.action, i, 10), std::span<const float>(z.data(), z.size()), "z");
      const nn::Vector executed = Eigen::Map<const nn::Vector>(&block.action[i * 10], 10);
      executor.Begin(executed);
      double reward = 0;
      bool done = false;
      uint32_t steps = 0;
      for (int k = 0; k < executor.horizon() && !done; ++k) {
        const nn::Vector a = executor.Action(k, obs);
        envs::StepResult r = reference->Step(std::span<const float>(a.data(), a.size()), obs);
        reward += r.reward;
        done = r.done;
        ++steps;
      }
      ExpectNear(Row(block.next_obs, i, spec.dim), obs, "next obs");
      EXPECT_NEAR(block.reward[i], reward, 1e-6);
      EXPECT_EQ(block.done[i], done ? 1.0f : 0.0f);
      EXPECT_EQ(block.env_steps[i], steps);
      if (done)
        reference->Reset(
            BatchedSkillRollout::EpisodeSeed(options.seed, options.stream, env, ++episode), obs);
      ++checked;
    }
    EXPECT_EQ(checked, 7) << "env " << env;  // 60 steps = 2 episodes (3 skills each) + one skill
  }
}

TEST(BatchedSkillRolloutTest, BatchedOpenLoopDecoderMatchesAPerEnvironmentSkillExecutor) {
  ExpectMatchesPerEnvExecutor(proto::SkillModelConfig::OPEN_LOOP);
}

TEST(BatchedSkillRolloutTest, BatchedClosedLoopDecoderMatchesAPerEnvironmentSkillExecutor) {
  ExpectMatchesPerEnvExecutor(proto::SkillModelConfig::CLOSED_LOOP);
}

TEST(BatchedSkillRolloutTest, FlatPolicyActsInTheEnvironmentsActionSpaceOneStepPerTransition) {
  const ObsSpec spec = Spec();
  Models m = MakeModels(spec, proto::SkillModelConfig::OPEN_LOOP, /*flat=*/true);
  auto rollout = MakeRollout(m, 2, 8, {.seed = 3, .stream = 0, .deterministic = true});
  EXPECT_EQ(rollout->horizon(), 1);
  TransitionBlock block(rollout->obs_dim(), rollout->action_dim());
  for (int t = 0; t < 8; ++t) rollout->Step(2, &block);
  ASSERT_EQ(block.size(), 16);
  auto reference = envs::MakeMazeEnv(DemoMaze(8)).value();
  std::vector<float> obs(spec.dim);
  reference->Reset(BatchedSkillRollout::EpisodeSeed(3, 0, 1, 0), obs);
  int step = 0;
  for (int i = 0; i < block.size(); ++i) {
    EXPECT_EQ(block.env_steps[i], 1u);
    if (block.env[i] != 1) continue;
    const nn::Vector a = m.policy->Act(obs, nullptr, true);
    ExpectNear(Row(block.action, i, 2), std::span<const float>(a.data(), a.size()), "flat action");
    envs::StepResult r = reference->Step(std::span<const float>(a.data(), a.size()), obs);
    ExpectNear(Row(block.next_obs, i, spec.dim), obs, "next obs");
    EXPECT_EQ(block.done[i], r.done ? 1.0f : 0.0f);
    ++step;
  }
  EXPECT_EQ(step, 8);
  EXPECT_EQ(block.done.back(), 1.0f);
}

TEST(BatchedSkillRolloutTest, SameSeedAndStreamReproduceTheTransitionsAndAnotherStreamDiffers) {
  const ObsSpec spec = Spec();
  Models m = MakeModels(spec, proto::SkillModelConfig::OPEN_LOOP);
  auto run = [&](uint64_t stream) {
    auto rollout = MakeRollout(m, 2, 30, {.seed = 9, .stream = stream});
    TransitionBlock block(rollout->obs_dim(), rollout->action_dim());
    for (int t = 0; t < 40; ++t) rollout->Step(1, &block);
    return block;
  };
  const TransitionBlock a = run(0), b = run(0), c = run(1);
  EXPECT_EQ(a.action, b.action);
  EXPECT_EQ(a.next_obs, b.next_obs);
  EXPECT_NE(a.action, c.action);
}

TEST(BatchedSkillRolloutTest, RejectsAPolicyWhoseActionSizeIsNotTheSkillLatent) {
  const ObsSpec spec = Spec();
  Models skills = MakeModels(spec, proto::SkillModelConfig::OPEN_LOOP);
  Models flat = MakeModels(spec, proto::SkillModelConfig::OPEN_LOOP, /*flat=*/true);
  auto envs = BatchedSkillRollout::MakeEnvs(DemoMaze(10), 2).value();
  auto r = BatchedSkillRollout::Create(std::move(envs), flat.policy.get(), skills.skill.get(), {});
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("latent"), std::string::npos) << r.status().ToString();
}

}  // namespace
}  // namespace spirl::actor
