// EpisodeRunner on a scripted env: one policy call per H steps (every step for a flat
// agent), the summed reward, sticky success, the env's episode score, the end at done or
// the time limit, the observer's calls; the evaluation seeds and their summary.
#include "envs/episode_runner.h"

#include <gtest/gtest.h>

#include <optional>
#include <set>
#include <vector>

#include "common/config/config_errors.h"
#include "common/model/skill_model.h"
#include "common/model/skill_model_config.h"
#include "common/nn/random.h"

namespace spirl::envs {
namespace {

// Reward t at step t; success reported at `success_step` only (not sticky, so stickiness
// is the runner's); done at `end_step` or at the time limit; the score is steps * 0.5.
class ScriptedEnv : public Env {
 public:
  ScriptedEnv(int time_limit, int success_step, int end_step, bool has_score)
      : time_limit_(time_limit),
        success_step_(success_step),
        end_step_(end_step),
        has_score_(has_score) {
    spec_.Add("state", 2);
  }
  const ObsSpec& observation_spec() const override { return spec_; }
  const ActionSpec& action_spec() const override { return action_spec_; }
  void Reset(uint64_t seed, std::span<float> obs) override {
    seeds.push_back(seed);
    step_ = 0;
    obs[0] = static_cast<float>(seed);
    obs[1] = 0.0f;
  }
  StepResult Step(std::span<const float> action, std::span<float> obs) override {
    ++step_;
    actions.emplace_back(action.begin(), action.end());
    obs[0] = static_cast<float>(step_);
    obs[1] = action[0];
    StepResult r;
    r.reward = static_cast<float>(step_);
    r.info.success = step_ == success_step_;
    r.info.truncated = step_ >= time_limit_;
    r.done = r.info.truncated || step_ == end_step_;
    r.info.step = step_;
    return r;
  }
  std::optional<double> episode_score() const override {
    if (!has_score_) return std::nullopt;
    return 0.5 * step_;
  }

  std::vector<uint64_t> seeds;
  std::vector<std::vector<float>> actions;

 private:
  ObsSpec spec_;
  ActionSpec action_spec_{.dim = 2};
  int time_limit_, success_step_, end_step_;
  bool has_score_;
  int step_ = 0;
};

// A small open-loop skill model of horizon `h` over the scripted env's 2-d observation.
std::unique_ptr<model::SkillModel> SmallSkillModel(int h) {
  proto::SkillModelConfig c;
  c.set_horizon(h);
  c.set_latent_dim(3);
  c.set_hidden(8);
  c.set_prior_layers(2);
  config::ConfigErrors errors;
  model::ResolveSkillModelConfig(&c, "scripted", errors);
  nn::Rng rng(3);
  return std::make_unique<model::SkillModel>(
      c, model::SkillModelDims{.action_dim = 2, .prior_input_dim = 2, .decoder_state_dim = 0},
      &rng);
}

TEST(EpisodeRunnerTest, ASkillAgentIsAskedOncePerHorizonUntilTheTimeLimit) {
  ScriptedEnv env(/*time_limit=*/10, /*success_step=*/3, /*end_step=*/-1, /*has_score=*/true);
  auto model = SmallSkillModel(4);
  auto executor = model::SkillExecutor::Create(model.get(), env.observation_spec());
  ASSERT_TRUE(executor.ok()) << executor.status().ToString();
  EpisodeRunner runner(&env, &*executor);
  EXPECT_EQ(runner.horizon(), 4);
  std::vector<float> asked_at;  // obs[0] (the step count) at each decision
  const EpisodePolicy policy = [&](std::span<const float> obs) {
    asked_at.push_back(obs[0]);
    return nn::Vector::Constant(3, 0.25f);
  };
  std::vector<int> observed;
  const EpisodeResult r = runner.Run(42, policy, [&](int step, std::span<const float> obs) {
    observed.push_back(step);
    EXPECT_EQ(obs[0], step == 0 ? 42.0f : static_cast<float>(step));
  });
  EXPECT_EQ(asked_at, (std::vector<float>{42, 4, 8}));  // steps 0, 4, 8 of 10
  EXPECT_EQ(r.decisions, 3);
  EXPECT_EQ(r.length, 10);
  EXPECT_EQ(r.ret, 55.0);   // 1 + ... + 10
  EXPECT_TRUE(r.success);   // reported at step 3 only
  EXPECT_EQ(r.score, 5.0);  // the env's score after the last step
  EXPECT_EQ(r.seed, 42u);
  EXPECT_EQ(env.seeds, std::vector<uint64_t>{42});
  EXPECT_EQ(observed, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
  EXPECT_TRUE(runner.done());
  // The decoder's actions were executed, not the skill itself.
  ASSERT_EQ(env.actions.size(), 10u);
  EXPECT_EQ(env.actions[0].size(), 2u);
}

TEST(EpisodeRunnerTest, AFlatAgentActsEveryStepWithItsOwnAction) {
  ScriptedEnv env(/*time_limit=*/5, /*success_step=*/-1, /*end_step=*/-1, /*has_score=*/false);
  EpisodeRunner runner(&env, nullptr);
  EXPECT_EQ(runner.horizon(), 1);
  int calls = 0;
  const EpisodeResult r = runner.Run(7, [&](std::span<const float>) {
    ++calls;
    return nn::Vector::Constant(2, static_cast<float>(calls));
  });
  EXPECT_EQ(calls, 5);
  EXPECT_EQ(r.decisions, 5);
  EXPECT_EQ(r.length, 5);
  EXPECT_EQ(r.ret, 15.0);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.score, 0.0);  // no episode score
  ASSERT_EQ(env.actions.size(), 5u);
  for (int t = 0; t < 5; ++t) EXPECT_EQ(env.actions[t], std::vector<float>(2, t + 1.0f));
}

TEST(EpisodeRunnerTest, AnEpisodeEndingInsideASkillStopsThereAndStepReportsIt) {
  ScriptedEnv env(/*time_limit=*/100, /*success_step=*/-1, /*end_step=*/6, /*has_score=*/true);
  auto model = SmallSkillModel(4);
  auto executor = model::SkillExecutor::Create(model.get(), env.observation_spec()).value();
  EpisodeRunner runner(&env, &executor);
  const EpisodePolicy policy = [](std::span<const float>) { return nn::Vector::Zero(3); };
  runner.Reset(1);
  const Decision first = runner.Step(policy);
  EXPECT_EQ(first.steps, 4);
  EXPECT_EQ(first.reward, 10.0);
  EXPECT_FALSE(first.done);
  EXPECT_EQ(first.action.size(), 3);
  const Decision second = runner.Step(policy);
  EXPECT_EQ(second.steps, 2);  // steps 5 and 6
  EXPECT_EQ(second.reward, 11.0);
  EXPECT_TRUE(second.done);
  EXPECT_FALSE(second.truncated);  // a terminal end, not the time limit
  EXPECT_TRUE(runner.done());
  EXPECT_EQ(runner.obs()[0], 6.0f);  // the last observation
  EXPECT_EQ(runner.episode().length, 6);
  EXPECT_EQ(runner.episode().decisions, 2);
  EXPECT_EQ(runner.episode().score, 3.0);
  // A new episode starts from scratch.
  const EpisodeResult again = runner.Run(2, policy);
  EXPECT_EQ(again.seed, 2u);
  EXPECT_EQ(again.length, 6);
  EXPECT_EQ(again.ret, 21.0);
  EXPECT_EQ(again.decisions, 2);
  EXPECT_EQ(env.seeds, (std::vector<uint64_t>{1, 2}));
}

// Only the decision that reaches the time limit is truncated, also inside a skill.
TEST(EpisodeRunnerTest, TheDecisionThatReachesTheTimeLimitIsTruncated) {
  ScriptedEnv env(/*time_limit=*/6, /*success_step=*/-1, /*end_step=*/-1, /*has_score=*/false);
  auto model = SmallSkillModel(4);
  auto executor = model::SkillExecutor::Create(model.get(), env.observation_spec()).value();
  EpisodeRunner runner(&env, &executor);
  const EpisodePolicy policy = [](std::span<const float>) { return nn::Vector::Zero(3); };
  runner.Reset(1);
  const Decision first = runner.Step(policy);
  EXPECT_FALSE(first.done);
  EXPECT_FALSE(first.truncated);
  const Decision second = runner.Step(policy);
  EXPECT_EQ(second.steps, 2);
  EXPECT_TRUE(second.done);
  EXPECT_TRUE(second.truncated);
}

TEST(EpisodeRunnerDeathTest, StepAfterTheEpisodeEndedIsAProgrammerError) {
  ScriptedEnv env(/*time_limit=*/1, /*success_step=*/-1, /*end_step=*/-1, /*has_score=*/false);
  EpisodeRunner runner(&env, nullptr);
  const EpisodePolicy policy = [](std::span<const float>) { return nn::Vector::Zero(2); };
  runner.Run(0, policy);
  EXPECT_DEATH(runner.Step(policy), "after the episode ended");
}

TEST(EvaluationSeedTest, IsTheTrainersFormulaAndDistinctPerRoundEpisodeAndMode) {
  std::set<uint64_t> seen;
  for (uint64_t round = 0; round < 20; ++round) {
    for (int e = 0; e < 100; ++e) {
      for (bool stochastic : {false, true}) {
        // What SacTrainer::Evaluate and the evaluator daemon have always used.
        EXPECT_EQ(EvaluationSeed(round, e, stochastic),
                  nn::MixSeed(round * 1000 + static_cast<uint64_t>(e) + (stochastic ? 500 : 0)));
        seen.insert(EvaluationSeed(round, e, stochastic));
      }
    }
  }
  EXPECT_EQ(seen.size(), 20u * 100u * 2u);
}

TEST(SummarizeEpisodesTest, AddsEachEpisodesShareInOrder) {
  const std::vector<EpisodeResult> episodes = {{.success = true, .ret = 1.0, .score = 2.0},
                                               {.success = false, .ret = 2.0, .score = 0.0},
                                               {.success = true, .ret = 0.5, .score = 1.0}};
  const EpisodeSummary s = SummarizeEpisodes(episodes);
  EXPECT_EQ(s.episodes, 3);
  EXPECT_EQ(s.success_rate, 1.0 / 3 + 1.0 / 3);
  EXPECT_EQ(s.mean_return, 1.0 / 3 + 2.0 / 3 + 0.5 / 3);
  EXPECT_EQ(s.mean_score, 2.0 / 3 + 0.0 / 3 + 1.0 / 3);
  EXPECT_EQ(SummarizeEpisodes({}).episodes, 0);
}

}  // namespace
}  // namespace spirl::envs
