// Numerical-core benchmarks: the MLP and LSTM workloads of SPiRL's learner.
//   BM_MlpForwardBackward/256: MLP 30 -> 5 x 256 -> 20, batch 256, forward + backward + Adam.
//   BM_LstmUnroll/128: LSTM width 128, batch 128, 10 steps, forward + backward.

#include <benchmark/benchmark.h>

#include "common/nn/lstm_cell.h"
#include "common/nn/mlp.h"
#include "common/optim/adam.h"

namespace spirl::nn {
namespace {

void BM_MlpForwardBackward(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const int batch = 256;
  Rng rng(1);
  Mlp mlp("mlp",
          MlpSpec{.input = 30,
                  .hidden = {width, width, width, width, width},
                  .output = 20,
                  .activation = Activation::kLeakyRelu},
          &rng);
  ParameterList params = mlp.Parameters();
  optim::Adam adam(params, optim::AdamOptions{.lr = 3e-4});
  const Matrix x = rng.NormalMatrix(30, batch);
  const Matrix target = rng.NormalMatrix(20, batch);
  Tape tape;
  for (auto _ : state) {
    tape.Clear();
    ZeroGrads(params);
    Var loss =
        MseLoss(mlp.Forward(tape, tape.Constant(x), /*training=*/true), tape.Constant(target));
    tape.Backward(loss);
    adam.Step();
    benchmark::DoNotOptimize(loss.scalar());
  }
  state.SetItemsProcessed(state.iterations() * batch);
}
BENCHMARK(BM_MlpForwardBackward)->Arg(256)->Unit(benchmark::kMillisecond);

void BM_LstmUnroll(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const int batch = 128, steps = 10, input = 8;
  Rng rng(2);
  LstmCell cell("lstm", input, width, &rng);
  ParameterList params = cell.Parameters();
  std::vector<Matrix> xs;
  for (int t = 0; t < steps; ++t) xs.push_back(rng.NormalMatrix(input, batch));
  Tape tape;
  for (auto _ : state) {
    tape.Clear();
    ZeroGrads(params);
    LstmState s = cell.ZeroState(tape, batch);
    std::vector<Var> hs;
    for (const Matrix& x : xs) {
      s = cell.Step(tape, tape.Constant(x), s);
      hs.push_back(s.h);
    }
    Var loss = Mean(Square(ConcatRows(hs)));
    tape.Backward(loss);
    benchmark::DoNotOptimize(loss.scalar());
  }
  state.SetItemsProcessed(state.iterations() * batch);
}
BENCHMARK(BM_LstmUnroll)->Arg(128)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace spirl::nn
