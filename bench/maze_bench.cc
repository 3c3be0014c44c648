// Maze domain benchmarks: raw environment steps/s on the 40 x 40 target layout (local-wall
// physics, and the full-wall model for comparison), batched stepping, and scripted episode
// collection. Items/s = environment steps/s.
#include <benchmark/benchmark.h>

#include <random>

#include "collect/layout_episodes.h"
#include "envs/builtin_layouts.h"
#include "envs/env_batch.h"
#include "envs/maze_env.h"

namespace spirl::actor {
namespace {

std::shared_ptr<const envs::MazeLayout> Target40() {
  static auto layout =
      std::make_shared<const envs::MazeLayout>(envs::BuiltinLayout("target40").value());
  return layout;
}

// Pre-drawn actions so the benchmark measures the environment, not the random generator.
std::vector<float> RandomActions(int count) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> actions(2 * count);
  for (float& a : actions) a = u(rng);
  return actions;
}

void StepMaze(benchmark::State& state, envs::WallPhysics physics) {
  envs::MazeEnvOptions options;
  options.physics = physics;
  auto env = envs::MazeEnv::Create(Target40(), options).value();
  std::vector<float> obs(env->observation_spec().dim);
  const std::vector<float> actions = RandomActions(4096);
  env->Reset(0, obs);
  uint64_t episode = 0;
  size_t t = 0;
  for (auto _ : state) {
    const envs::StepResult result =
        env->Step(std::span<const float>(actions).subspan(2 * (t++ & 4095), 2), obs);
    if (result.done) env->Reset(++episode, obs);
    benchmark::DoNotOptimize(obs.data());
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_MazeStep(benchmark::State& state) { StepMaze(state, envs::WallPhysics::kLocal); }
BENCHMARK(BM_MazeStep);

void BM_MazeStepFullWalls(benchmark::State& state) { StepMaze(state, envs::WallPhysics::kFull); }
BENCHMARK(BM_MazeStepFullWalls);

// Bare mj_step on the local-wall model: the floor under BM_MazeStep.
void BM_MazeBareMjStep(benchmark::State& state) {
  envs::SharedMjModel model = envs::MazeEnv::LocalWallModel();
  envs::MjDataPtr data = envs::MakeMjData(model.get());
  data->qpos[0] = data->qpos[1] = 1.5;
  for (auto _ : state) mj_step(model.get(), data.get());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_MazeBareMjStep);

void BM_MazeEnvBatchStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<std::unique_ptr<envs::Env>> envs;
  for (int i = 0; i < n; ++i) envs.push_back(envs::MazeEnv::Create(Target40(), {}).value());
  envs::EnvBatch batch(std::move(envs));
  batch.ResetAll(0);
  const std::vector<float> actions = RandomActions(n * 64);
  size_t t = 0;
  for (auto _ : state) {
    batch.Step(std::span<const float>(actions).subspan(2 * n * (t++ & 63), 2 * n));
    benchmark::DoNotOptimize(batch.observations().data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_MazeEnvBatchStep)->Arg(16);

// One layout's worth of scripted episodes (default collect options), one thread.
void BM_CollectEpisodes(benchmark::State& state) {
  collect::MazeCollectOptions options;
  int64_t layout = 0, steps = 0, episodes = 0;
  for (auto _ : state) {
    collect::LayoutEpisodes batch = RunLayoutEpisodes(options, layout++).value();
    for (const auto& e : batch.kept) steps += e.length();
    episodes += static_cast<int64_t>(batch.kept.size());
  }
  state.SetItemsProcessed(steps);
  state.counters["episodes/s"] =
      benchmark::Counter(static_cast<double>(episodes), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CollectEpisodes)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace spirl::actor
