// Block-stacking benchmarks: environment control steps/s with 11 blocks (the target task)
// and 5 (the data), the bare mj_step under them, and scripted collection episodes.
// Items/s = control steps/s; the "physics_steps" counter is mj_step calls per second.
#include <benchmark/benchmark.h>

#include <random>

#include "collect/block_stack/block_stack_collector.h"
#include "envs/block_stack/block_stack_env.h"

namespace spirl::actor {
namespace {

// Pre-drawn actions so the benchmark measures the environment, not the random generator.
std::vector<float> RandomActions(int count) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> actions(3 * count);
  for (float& a : actions) a = u(rng);
  return actions;
}

void StepBlocks(benchmark::State& state, int num_blocks) {
  envs::BlockStackEnvOptions options;
  options.num_blocks = num_blocks;
  auto env = envs::BlockStackEnv::Create(options).value();
  std::vector<float> obs(env->observation_spec().dim);
  const std::vector<float> actions = RandomActions(4096);
  env->Reset(0, obs);
  uint64_t episode = 0;
  size_t t = 0;
  for (auto _ : state) {
    const envs::StepResult result =
        env->Step(std::span<const float>(actions).subspan(3 * (t++ & 4095), 3), obs);
    if (result.done) env->Reset(++episode, obs);
    benchmark::DoNotOptimize(obs.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["physics_steps"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * options.frame_skip, benchmark::Counter::kIsRate);
}

// The target task: 11 blocks in a row, random actions, one thread.
void BM_BlockStackStep(benchmark::State& state) { StepBlocks(state, 11); }
BENCHMARK(BM_BlockStackStep);

void BM_BlockStackStepFiveBlocks(benchmark::State& state) { StepBlocks(state, 5); }
BENCHMARK(BM_BlockStackStepFiveBlocks);

// Bare mj_step on the 11-block model at rest (gripper above the row): the floor under
// BM_BlockStackStep's physics.
void BM_BlockStackBareMjStep(benchmark::State& state) {
  auto env = envs::BlockStackEnv::Create({}).value();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  envs::MjDataPtr data = envs::MakeMjData(env->model());
  mj_copyData(data.get(), env->model(), env->data());
  for (auto _ : state) mj_step(env->model(), data.get());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BlockStackBareMjStep);

// One scripted collection episode (5 blocks, noise 0.1) per iteration; items = steps.
void BM_BlockStackScriptedEpisode(benchmark::State& state) {
  collect::BlockStackCollectOptions options;
  envs::BlockStackEnvOptions env_options = options.env;
  env_options.episode_length = options.max_steps;
  auto env = envs::BlockStackEnv::Create(env_options).value();
  int64_t index = 0, steps = 0;
  for (auto _ : state) {
    const collect::BlockStackEpisodeResult r = RunBlockStackEpisode(options, index++, *env);
    steps += r.episode.length();
    benchmark::DoNotOptimize(r.episode.rewards.data());
  }
  state.SetItemsProcessed(steps);
}
BENCHMARK(BM_BlockStackScriptedEpisode)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace spirl::actor
