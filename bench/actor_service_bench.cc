// Actor benchmarks on the demo maze with random-initialised models of the default
// pretraining size (skill model: H = 10, nz = 10, width 128, 7-layer prior; SPiRL policy of
// the prior's shape):
//   BM_ActorRollout: BatchedSkillRollout with N envs (16 = actor.envs' default): one policy
//     forward per skill boundary for every env that needs one, one batched decoder call;
//     items = low-level env steps (env_steps_per_s counter), policy and decoder included.
//   BM_ActorRolloutClosedLoop: the same with the closed-loop decoder (one decoder pass per
//     low-level step).
//   BM_ActorEnvBatchOnly: the 16 environments alone (zero actions), the floor under the above.
//   BM_ActorRolloutPerEnvExecutor: the unbatched reference (one SkillExecutor and one policy
//     call per env, as SacTrainer does), to show what batching buys.
// Single thread; "per core" figures are these rates.

#include <benchmark/benchmark.h>

#include "actor/service/batched_skill_rollout.h"
#include "common/config/config_errors.h"
#include "common/config/train_config.h"
#include "common/model/skill_executor.h"
#include "common/model/skill_model_config.h"
#include "env_spec/maze_env_config.h"
#include "envs/env_factory.h"

namespace spirl::actor {
namespace {

proto::MazeEnvConfig Demo() {
  proto::MazeEnvConfig c;
  c.set_layout("demo");
  return c;
}

struct DefaultModels {
  std::unique_ptr<model::SkillModel> skill;
  std::unique_ptr<model::PolicyNet> policy;
  explicit DefaultModels(const ObsSpec& spec, proto::SkillModelConfig::Decoder decoder) {
    proto::SkillModelConfig c;
    c.set_decoder(decoder);
    config::ConfigErrors errors;
    model::ResolveSkillModelConfig(&c, "maze", errors);
    nn::Rng rng(1);
    const int state_dim = decoder == proto::SkillModelConfig::CLOSED_LOOP ? spec.dim : 0;
    skill = std::make_unique<model::SkillModel>(
        c,
        model::SkillModelDims{
            .action_dim = 2, .prior_input_dim = 18, .decoder_state_dim = state_dim},
        &rng);
    proto::SacAgentConfig agent;
    config::ResolveSacAgentConfig(&agent, errors);
    policy = model::PolicyNet::Create(agent, spec, 10, &skill->config(), &rng).value();
  }
};

void RunRollout(benchmark::State& state, proto::SkillModelConfig::Decoder decoder) {
  const int n = static_cast<int>(state.range(0));
  auto envs = BatchedSkillRollout::MakeEnvs(Demo(), n).value();
  DefaultModels models(envs->observation_spec(), decoder);
  auto rollout = BatchedSkillRollout::Create(std::move(envs), models.policy.get(),
                                             models.skill.get(), {.seed = 1})
                     .value();
  TransitionBlock block(rollout->obs_dim(), rollout->action_dim());
  for (auto _ : state) {
    rollout->Step(1, &block);
    if (block.size() > 1024) block.Clear();
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["env_steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * n), benchmark::Counter::kIsRate);
}

void BM_ActorRollout(benchmark::State& state) {
  RunRollout(state, proto::SkillModelConfig::OPEN_LOOP);
}
BENCHMARK(BM_ActorRollout)->Arg(16)->Arg(64)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

void BM_ActorRolloutClosedLoop(benchmark::State& state) {
  RunRollout(state, proto::SkillModelConfig::CLOSED_LOOP);
}
BENCHMARK(BM_ActorRolloutClosedLoop)->Arg(16)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

void BM_ActorEnvBatchOnly(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  auto envs = BatchedSkillRollout::MakeEnvs(Demo(), n).value();
  for (int i = 0; i < n; ++i) envs->Reset(i, static_cast<uint64_t>(i));
  const std::vector<float> actions(static_cast<size_t>(n) * envs->action_spec().dim, 0.1f);
  for (auto _ : state) {
    envs->Step(actions);
    for (int i = 0; i < n; ++i) {
      if (envs->results()[i].done) envs->Reset(i, static_cast<uint64_t>(i));
    }
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["env_steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * n), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ActorEnvBatchOnly)->Arg(16)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

void BM_ActorRolloutPerEnvExecutor(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<std::unique_ptr<envs::MazeEnv>> envs;
  for (int i = 0; i < n; ++i) envs.push_back(envs::MakeMazeEnv(Demo()).value());
  const ObsSpec spec = envs[0]->observation_spec();
  DefaultModels models(spec, proto::SkillModelConfig::OPEN_LOOP);
  std::vector<model::SkillExecutor> executors;
  std::vector<std::vector<float>> obs(n, std::vector<float>(spec.dim));
  for (int i = 0; i < n; ++i) {
    executors.push_back(model::SkillExecutor::Create(models.skill.get(), spec).value());
    envs[i]->Reset(static_cast<uint64_t>(i), obs[i]);
  }
  nn::Rng rng(2);
  const int horizon = executors[0].horizon();
  int64_t steps = 0;
  for (auto _ : state) {  // one iteration = one skill in every env (H steps each)
    for (int i = 0; i < n; ++i) {
      executors[i].Begin(models.policy->Act(obs[i], &rng, false));
      for (int k = 0; k < horizon; ++k) {
        const nn::Vector a = executors[i].Action(k, obs[i]);
        if (envs[i]->Step(std::span<const float>(a.data(), a.size()), obs[i]).done) {
          envs[i]->Reset(static_cast<uint64_t>(steps), obs[i]);
        }
        ++steps;
      }
    }
  }
  state.SetItemsProcessed(steps);
  state.counters["env_steps_per_s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ActorRolloutPerEnvExecutor)->Arg(16)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

}  // namespace
}  // namespace spirl::actor
