// SAC benchmarks at the maze sizes:
//   BM_PriorSacUpdate/BATCH/THREADS: one full SPiRL update (policy, alpha, critics, Polyak
//     targets), batch 256; policy/prior 8-layer MLPs of width 128 with BatchNorm, critics
//     2 x 256; on 1 or 2 threads (SacAgent::SetThreads: the critics' halves in parallel).
//     As in training: a replay ring of 100,000 transitions along one trajectory (s' of one is
//     s of the next), one new transition inserted and a batch sampled per update, the prior
//     cache already holding what it would hold by then (counter prior_hit_rate).
//   BM_PriorSacUpdateNoCache/BATCH/THREADS: the same with prior_cache_entries 0 (the prior
//     evaluated on every batch, as before the cache; PyTorch's reference does that too).
//   BM_PriorSacUpdateEnsemble/BATCH/THREADS/CRITICS: BM_PriorSacUpdate with agent.num_critics
//     CRITICS (REDQ's ensemble: every critic fitted, two target critics evaluated).
//   BM_PriorSacUpdateKitchen/BATCH/THREADS: the same at the kitchen's sizes (critics 5 x 256).
//   BM_SkillDecode: decoding one skill into H actions for a batch of 16 environments.

#include <benchmark/benchmark.h>

#include "common/config/config_errors.h"
#include "common/config/train_config.h"
#include "common/model/skill_model.h"
#include "common/model/skill_model_config.h"
#include "env_spec/kitchen/kitchen_env_config.h"
#include "learner/sac/sac_agent.h"
#include "replay/table/transition_ring.h"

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

// A replay ring of `capacity` transitions along one random trajectory, and its next state.
struct ReplayStream {
  replay::TransitionRing ring;
  nn::Vector state;
  nn::Rng rng;
  ReplayStream(int64_t capacity, int obs_dim, int action_dim)
      : ring(capacity, obs_dim, action_dim), state(obs_dim), rng(11) {
    state = rng.NormalMatrix(obs_dim, 1);
    for (int64_t i = 0; i < capacity; ++i) Advance();
  }
  // Inserts (s, z, r, s', 0) and moves to s'.
  void Advance() {
    const nn::Vector next = rng.NormalMatrix(ring.obs_dim(), 1);
    const nn::Vector action = rng.UniformMatrix(ring.action_dim(), 1, -2, 2);
    ring.Insert(std::span<const float>(state.data(), state.size()),
                std::span<const float>(action.data(), action.size()), rng.Uniform(0, 1),
                std::span<const float>(next.data(), next.size()), false);
    state = next;
  }
};

// Updates on the stream: per iteration one insert, one sampled batch, one update. Before the
// timing the prior cache sees every state in the ring once (what the ring's states would have
// been looked up by the time they are all there).
void RunUpdates(benchmark::State& state, SacAgent& agent, ReplayStream& stream, int batch) {
  if (Status s = agent.SetThreads(static_cast<int>(state.range(1))); !s.ok()) {
    state.SkipWithError(s.ToString().c_str());
    return;
  }
  nn::Rng rng(1);
  const int64_t n = stream.ring.size();
  for (int64_t first = 0; first < n; first += 4096) {
    const int cols = static_cast<int>(std::min<int64_t>(4096, n - first));
    agent.Divergence(stream.ring.obs_storage().middleCols(first, cols), &rng);
  }
  const model::PriorOutputCache* cache = agent.prior_cache();
  const uint64_t hits0 = cache ? cache->hits() : 0, misses0 = cache ? cache->misses() : 0;
  for (auto _ : state) {
    stream.Advance();
    replay::TransitionBatch b = stream.ring.Sample(batch, &rng);
    benchmark::DoNotOptimize(agent.Update(b, &rng).critic_loss);
  }
  state.counters["updates_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  if (cache != nullptr) {
    const double hits = static_cast<double>(cache->hits() - hits0),
                 misses = static_cast<double>(cache->misses() - misses0);
    state.counters["prior_hit_rate"] = hits + misses > 0 ? hits / (hits + misses) : 0.0;
  }
}

constexpr int64_t kReplayCapacity = 100000;  // TrainConfig.replay_capacity's default

void MazeUpdate(benchmark::State& state, bool cache, int critics = 2) {
  const int batch = static_cast<int>(state.range(0));
  MazeSizes sizes;
  nn::Rng rng(1);
  model::SkillModel skill(sizes.model_config,
                          model::SkillModelDims{.action_dim = 2, .prior_input_dim = 18}, &rng);
  proto::SacAgentConfig config;
  config.set_batch_size(batch);
  if (!cache) config.set_prior_cache_entries(0);
  if (critics != 2) config.set_num_critics(critics);
  config::ConfigErrors errors;
  config::ResolveSacAgentConfig(&config, errors);
  auto agent = SacAgent::Create(config, sizes.spec, 2, &skill, 1);
  if (!agent.ok()) {
    state.SkipWithError(agent.status().ToString().c_str());
    return;
  }
  ReplayStream stream(kReplayCapacity, sizes.spec.dim, 10);
  RunUpdates(state, **agent, stream, batch);
}

void BM_PriorSacUpdate(benchmark::State& state) { MazeUpdate(state, /*cache=*/true); }
BENCHMARK(BM_PriorSacUpdate)->Args({256, 1})->Args({256, 2})->Unit(benchmark::kMillisecond);

void BM_PriorSacUpdateEnsemble(benchmark::State& state) {
  MazeUpdate(state, /*cache=*/true, static_cast<int>(state.range(2)));
}
BENCHMARK(BM_PriorSacUpdateEnsemble)
    ->Args({256, 1, 5})
    ->Args({256, 2, 5})
    ->Args({256, 1, 10})
    ->Unit(benchmark::kMillisecond);

void BM_PriorSacUpdateNoCache(benchmark::State& state) { MazeUpdate(state, /*cache=*/false); }
BENCHMARK(BM_PriorSacUpdateNoCache)->Args({256, 1})->Args({256, 2})->Unit(benchmark::kMillisecond);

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
  ReplayStream stream(kReplayCapacity, spec.dim, 10);
  RunUpdates(state, **agent, stream, batch);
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
