// Kitchen benchmarks: environment control steps/s (40 physics steps each) under random
// actions, the bare mj_step under them, and scripted collection episodes.
// Items/s = control steps/s; the "physics_steps" counter is mj_step calls per second.
#include <benchmark/benchmark.h>

#include <random>

#include "collect/kitchen/kitchen_collector.h"
#include "envs/kitchen/kitchen_env.h"

namespace spirl::actor {
namespace {

// Pre-drawn actions, each held for 5 steps so the end effector travels and makes contact.
std::vector<float> RandomKitchenActions(int count) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> actions(4 * count);
  for (int t = 0; t < count; t += 5) {
    const float a[4] = {u(rng), u(rng), u(rng), u(rng)};
    for (int k = t; k < std::min(count, t + 5); ++k)
      for (int i = 0; i < 4; ++i) actions[4 * k + i] = a[i];
  }
  return actions;
}

// The target task under random actions, one thread.
void BM_KitchenStep(benchmark::State& state) {
  const envs::KitchenEnvOptions options;
  auto env = envs::KitchenEnv::Create(options).value();
  std::vector<float> obs(env->observation_spec().dim);
  const std::vector<float> actions = RandomKitchenActions(4096);
  env->Reset(0, obs);
  uint64_t episode = 0;
  size_t t = 0;
  for (auto _ : state) {
    const envs::StepResult result =
        env->Step(std::span<const float>(actions).subspan(4 * (t++ & 4095), 4), obs);
    if (result.done) env->Reset(++episode, obs);
    benchmark::DoNotOptimize(obs.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["physics_steps"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * options.frame_skip, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_KitchenStep);

// Bare mj_step of the kitchen model at rest: the floor under BM_KitchenStep's physics.
void BM_KitchenBareMjStep(benchmark::State& state) {
  auto env = envs::KitchenEnv::Create().value();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  envs::MjDataPtr data = envs::MakeMjData(env->model());
  mj_copyData(data.get(), env->model(), env->data());
  for (auto _ : state) mj_step(env->model(), data.get());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_KitchenBareMjStep);

// One scripted collection episode (2..4 subtasks, noise 0.1) per iteration; items = steps.
void BM_KitchenScriptedEpisode(benchmark::State& state) {
  collect::KitchenCollectOptions options;
  envs::KitchenEnvOptions env_options = options.env;
  env_options.episode_length = options.max_steps;
  auto env = envs::KitchenEnv::Create(env_options).value();
  int64_t index = 0, steps = 0;
  for (auto _ : state) {
    const collect::KitchenEpisodeResult r = RunKitchenEpisode(options, index++, *env);
    steps += r.episode.length();
    benchmark::DoNotOptimize(r.episode.rewards.data());
  }
  state.SetItemsProcessed(steps);
}
BENCHMARK(BM_KitchenScriptedEpisode)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace spirl::actor
