// BM_SkillPretrainStep/B/T: one SPiRL pretraining step (loss, backward, RAdam) at the
// reference sizes: H = 10, nz = 10, width 128, prior 1 + 6 layers, batch B = 128, maze
// action/prior dims; on T = 1 thread, or 2 (the prior's part beside the encoder's and
// decoder's: SkillModel::LossAndBackward, as `spirl pretrain` with run.threads: 2).

#include <benchmark/benchmark.h>

#include <memory>

#include "common/config/config_errors.h"
#include "common/model/skill_model.h"
#include "common/model/skill_model_config.h"
#include "common/optim/radam.h"

namespace spirl::model {
namespace {

void BM_SkillPretrainStep(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  std::unique_ptr<SideThread> side;
  if (state.range(1) == 2) side = std::make_unique<SideThread>();
  proto::SkillModelConfig config;
  config::ConfigErrors errors;
  ResolveSkillModelConfig(&config, "maze", errors);
  const SkillModelDims dims{.action_dim = 2, .prior_input_dim = 18};
  nn::Rng rng(1);
  SkillModel model(config, dims, &rng);
  optim::RAdam radam(model.Parameters(), optim::RAdamOptions{.lr = 1e-3});
  SkillBatch data;
  for (int t = 0; t < 10; ++t) data.actions.push_back(rng.UniformMatrix(2, batch, -1, 1));
  data.prior_input = rng.NormalMatrix(18, batch);
  for (auto _ : state) {
    radam.ZeroGrad();
    const SkillLossValues losses = model.LossAndBackward(data, 1e-2f, &rng, side.get());
    radam.Step();
    benchmark::DoNotOptimize(losses.total);
  }
  state.counters["steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SkillPretrainStep)->Args({128, 1})->Args({128, 2})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace spirl::model
