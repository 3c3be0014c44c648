// SAC benchmarks at the maze sizes:
//   BM_PriorSacUpdate/BATCH/THREADS: one full SPiRL update (policy, alpha, critics, Polyak
//     targets), batch 256; policy/prior 8-layer MLPs of width 128 with BatchNorm, critics
//     2 x 256; on 1 or 2 threads (SacAgent::SetThreads: the critics' halves in parallel).
//   BM_PriorSacUpdateKitchen/BATCH/THREADS: the same at the kitchen's sizes (critics 5 x 256).
//   BM_SkillDecode: decoding one skill into H actions for a batch of 16 environments.

#include <benchmark/benchmark.h>

#include "common/config/config_errors.h"
#include "common/config/train_config.h"
#include "common/model/skill_model.h"
#include "common/model/skill_model_config.h"
#include "env_spec/kitchen/kitchen_env_config.h"
#include "learner/sac/sac_agent.h"

namespace spirl::learner {
namespace {

struct MazeSizes {
  ObsSpec spec;
  proto::SkillModelConfig model_config;
  MazeSizes() {
    spec.Add("position", 2);
    spec.Add("velocity", 2);
    spec.Add("walls", 16);
    spec.Add("goal", 2);
    config::ConfigErrors errors;
    model::ResolveSkillModelConfig(&model_config, "maze", errors);
  }
};

void BM_PriorSacUpdate(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  MazeSizes sizes;
  nn::Rng rng(1);
  model::SkillModel skill(sizes.model_config,
                          model::SkillModelDims{.action_dim = 2, .prior_input_dim = 18}, &rng);
  proto::SacAgentConfig config;
  config.set_batch_size(batch);
  config::ConfigErrors errors;
  config::ResolveSacAgentConfig(&config, errors);
  auto agent = SacAgent::Create(config, sizes.spec, 2, &skill, 1);
  if (!agent.ok()) {
    state.SkipWithError(agent.status().ToString().c_str());
    return;
  }
  if (Status s = (*agent)->SetThreads(static_cast<int>(state.range(1))); !s.ok()) {
    state.SkipWithError(s.ToString().c_str());
    return;
  }
  replay::TransitionBatch b{rng.NormalMatrix(sizes.spec.dim, batch),
                            rng.UniformMatrix(10, batch, -2, 2), rng.UniformMatrix(1, batch, 0, 1),
                            rng.NormalMatrix(sizes.spec.dim, batch), nn::Matrix::Zero(1, batch)};
  for (auto _ : state) benchmark::DoNotOptimize((*agent)->Update(b, &rng).critic_loss);
  state.counters["updates_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PriorSacUpdate)->Args({256, 1})->Args({256, 2})->Unit(benchmark::kMillisecond);

// The kitchen's sizes (deploy/configs/kitchen: prior 7 layers of 128 over the whole 31-d
// observation, critics 5 x 256, target divergence 5), where the critics are most of the work.
void BM_PriorSacUpdateKitchen(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  const ObsSpec spec = envs::KitchenObservationSpec(envs::KitchenEnvOptions{});
  proto::SkillModelConfig model_config;
  model_config.set_decoder(proto::SkillModelConfig::CLOSED_LOOP);
  config::ConfigErrors errors;
  model::ResolveSkillModelConfig(&model_config, "kitchen", errors);
  nn::Rng rng(1);
  model::SkillModel skill(model_config,
                          model::SkillModelDims{.action_dim = envs::KitchenActionSpec().dim,
                                                .prior_input_dim = spec.dim,
                                                .decoder_state_dim = spec.dim},
                          &rng);
  proto::SacAgentConfig config;
  config.set_batch_size(batch);
  config.set_target_divergence(5.0f);
  for (int i = 0; i < 5; ++i) config.add_critic_hidden(256);
  config.set_no_policy_extra_obs(true);
  config::ResolveSacAgentConfig(&config, errors);
  auto agent = SacAgent::Create(config, spec, envs::KitchenActionSpec().dim, &skill, 1);
  if (!agent.ok() || !errors.ok()) {
    state.SkipWithError(agent.ok() ? errors.ToStatus().ToString().c_str()
                                   : agent.status().ToString().c_str());
    return;
  }
  if (Status s = (*agent)->SetThreads(static_cast<int>(state.range(1))); !s.ok()) {
    state.SkipWithError(s.ToString().c_str());
    return;
  }
  replay::TransitionBatch b{rng.NormalMatrix(spec.dim, batch), rng.UniformMatrix(10, batch, -2, 2),
                            rng.UniformMatrix(1, batch, 0, 1), rng.NormalMatrix(spec.dim, batch),
                            nn::Matrix::Zero(1, batch)};
  for (auto _ : state) benchmark::DoNotOptimize((*agent)->Update(b, &rng).critic_loss);
  state.counters["updates_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PriorSacUpdateKitchen)->Args({256, 1})->Args({256, 2})->Unit(benchmark::kMillisecond);

void BM_SkillDecode(benchmark::State& state) {
  const int envs = static_cast<int>(state.range(0));
  MazeSizes sizes;
  nn::Rng rng(2);
  model::SkillModel skill(sizes.model_config,
                          model::SkillModelDims{.action_dim = 2, .prior_input_dim = 18}, &rng);
  const nn::Matrix z = rng.NormalMatrix(10, envs);
  for (auto _ : state) {
    nn::Tape tape;
    auto actions = skill.decoder().Decode(tape, tape.Constant(z), {});
    benchmark::DoNotOptimize(actions.back().value().data());
  }
  state.SetItemsProcessed(state.iterations() * envs);
}
BENCHMARK(BM_SkillDecode)->Arg(16)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace spirl::learner
