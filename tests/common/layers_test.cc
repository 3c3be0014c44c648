// Layer semantics (PyTorch conventions) and whole-network gradient checks.

#include <gtest/gtest.h>

#include "common/nn/batch_norm.h"
#include "common/nn/gradient_check.h"
#include "common/nn/linear.h"
#include "common/nn/lstm_cell.h"
#include "common/nn/mlp.h"

namespace spirl::nn {
namespace {

TEST(LinearTest, ComputesWeightTimesInputPlusBias) {
  Rng rng(1);
  Linear layer("fc", 2, 3, /*bias=*/true, &rng);
  layer.weight().value << 1, 2, 3, 4, 5, 6;
  layer.bias().value << 0.5, -0.5, 1;
  Tape tape;
  Matrix x(2, 1);
  x << 1, -1;
  Var y = layer.Forward(tape, tape.Constant(x));
  Matrix expected(3, 1);
  expected << 1 - 2 + 0.5, 3 - 4 - 0.5, 5 - 6 + 1;
  EXPECT_TRUE(y.value().isApprox(expected));
}

TEST(LinearTest, XavierNormalInitialisationHasTheRightSpread) {
  Rng rng(2);
  Linear layer("fc", 300, 200, /*bias=*/true, &rng);
  const Matrix& w = layer.weight().value;
  const double mean = w.mean();
  const double var = (w.array() - mean).square().mean();
  EXPECT_NEAR(mean, 0.0, 0.005);
  EXPECT_NEAR(var, 2.0 / (300 + 200), 0.0004);
  EXPECT_TRUE(layer.bias().value.isZero());
}

TEST(LinearTest, GradientsMatchFiniteDifferencesWithAndWithoutBias) {
  for (bool bias : {true, false}) {
    Rng rng(3);
    Linear layer("fc", 4, 3, bias, &rng);
    Matrix x = rng.NormalMatrix(4, 5);
    auto result = CheckParameterGradients([&](Tape& t) { return layer.Forward(t, t.Constant(x)); },
                                          layer.Parameters());
    EXPECT_TRUE(result.ok) << result.worst;
  }
}

TEST(BatchNormTest, TrainingModeNormalisesWithBatchStatisticsAndUpdatesRunningStats) {
  BatchNorm1d bn("bn", 2, /*eps=*/0.0f, /*momentum=*/0.1f);
  Matrix x(2, 4);
  x << 1, 2, 3, 4,  //
      10, 10, 20, 20;
  Tape tape;
  Var y = bn.Forward(tape, tape.Constant(x), /*training=*/true);
  // Feature 0: mean 2.5, biased var 1.25. Feature 1: mean 15, biased var 25.
  EXPECT_NEAR(y.value()(0, 0), (1 - 2.5) / std::sqrt(1.25), 1e-5);
  EXPECT_NEAR(y.value()(1, 3), (20 - 15) / 5.0, 1e-5);
  // Running stats: momentum 0.1 toward the batch mean and the *unbiased* variance.
  EXPECT_NEAR(bn.running_mean()(0, 0), 0.25, 1e-6);
  EXPECT_NEAR(bn.running_var()(0, 0), 0.9 + 0.1 * (1.25 * 4 / 3), 1e-5);
  EXPECT_NEAR(bn.running_var()(1, 0), 0.9 + 0.1 * (25.0 * 4 / 3), 1e-4);
}

TEST(BatchNormTest, EvalModeUsesRunningStatisticsAndLeavesThemAlone) {
  BatchNorm1d bn("bn", 1, /*eps=*/0.0f);
  Rng rng(4);
  Tape tape;
  for (int i = 0; i < 50; ++i) {
    bn.Forward(tape, tape.Constant((rng.NormalMatrix(1, 64).array() * 3.0f + 5.0f).matrix()), true);
  }
  EXPECT_NEAR(bn.running_mean()(0, 0), 5.0, 0.3);
  EXPECT_NEAR(bn.running_var()(0, 0), 9.0, 1.5);
  const Matrix mean_before = bn.running_mean();
  Var y = bn.Forward(tape, tape.Constant(Matrix::Constant(1, 1, 5.0f)), /*training=*/false);
  EXPECT_NEAR(y.value()(0, 0), (5.0 - mean_before(0, 0)) / std::sqrt(bn.running_var()(0, 0)), 1e-5);
  EXPECT_TRUE(bn.running_mean().isApprox(mean_before));
}

TEST(BatchNormTest, GradientsMatchFiniteDifferencesInBothModes) {
  for (bool training : {true, false}) {
    SCOPED_TRACE(training ? "training" : "eval");
    BatchNorm1d bn("bn", 3);
    Rng rng(5);
    ParameterList params = bn.Parameters();
    params[0]->value = rng.UniformMatrix(3, 1, 0.5f, 1.5f);
    params[1]->value = rng.NormalMatrix(3, 1);
    Matrix x = rng.NormalMatrix(3, 6);
    if (!training) {
      Tape warm;
      bn.Forward(warm, warm.Constant(rng.NormalMatrix(3, 16)), true);
    }
    auto program = [&](Tape& t, const std::vector<Var>& v) {
      return bn.Forward(t, v[0], training);
    };
    auto input_result = CheckGradients(program, {x});
    EXPECT_TRUE(input_result.ok) << input_result.worst;
    auto param_result = CheckParameterGradients(
        [&](Tape& t) { return bn.Forward(t, t.Constant(x), training); }, params);
    EXPECT_TRUE(param_result.ok) << param_result.worst;
  }
}

TEST(LstmCellTest, ForgetGateBiasStartsAtOneAndOthersAtZero) {
  Rng rng(6);
  LstmCell cell("lstm", 3, 4, &rng);
  const Matrix& bias = cell.Parameters()[2]->value;
  EXPECT_TRUE(bias.middleRows(0, 4).isZero());
  EXPECT_TRUE(bias.middleRows(4, 4).isOnes());
  EXPECT_TRUE(bias.middleRows(8, 8).isZero());
}

TEST(LstmCellTest, StepMatchesTheGateEquations) {
  Rng rng(7);
  LstmCell cell("lstm", 2, 1, &rng);
  ParameterList p = cell.Parameters();
  p[0]->value << 0.1, 0.5, 0.2, 0.6, 0.3, 0.7, 0.4, 0.8;  // 4 x 2 (Eigen's << fills row by row)
  p[1]->value << 0.1, -0.1, 0.2, -0.2;
  p[2]->value << 0.0, 1.0, 0.5, -0.5;
  Tape tape;
  Matrix x(2, 1);
  x << 1.0, 2.0;
  LstmState s{tape.Constant(Matrix::Constant(1, 1, 0.5f)),
              tape.Constant(Matrix::Constant(1, 1, -1.0f))};
  LstmState next = cell.Step(tape, tape.Constant(x), s);
  auto sigmoid = [](double v) { return 1.0 / (1.0 + std::exp(-v)); };
  // Rows of W_ih: i=(0.1,0.5) f=(0.2,0.6) g=(0.3,0.7) o=(0.4,0.8).
  const double gi = 0.1 * 1 + 0.5 * 2 + 0.1 * 0.5 + 0.0;
  const double gf = 0.2 * 1 + 0.6 * 2 - 0.1 * 0.5 + 1.0;
  const double gg = 0.3 * 1 + 0.7 * 2 + 0.2 * 0.5 + 0.5;
  const double go = 0.4 * 1 + 0.8 * 2 - 0.2 * 0.5 - 0.5;
  const double c = sigmoid(gf) * -1.0 + sigmoid(gi) * std::tanh(gg);
  const double h = sigmoid(go) * std::tanh(c);
  EXPECT_NEAR(next.c.value()(0, 0), c, 1e-5);
  EXPECT_NEAR(next.h.value()(0, 0), h, 1e-5);
}

TEST(LstmCellTest, GradientsThroughTenUnrolledStepsMatchFiniteDifferences) {
  Rng rng(8);
  LstmCell cell("lstm", 3, 4, &rng);
  Linear head("head", 4, 2, true, &rng);
  std::vector<Matrix> inputs;
  for (int t = 0; t < 10; ++t) inputs.push_back(rng.NormalMatrix(3, 2));
  auto unroll = [&](Tape& tape, const std::vector<Var>& xs) {
    LstmState s = cell.ZeroState(tape, 2);
    std::vector<Var> outs;
    for (const Var& x : xs) {
      s = cell.Step(tape, x, s);
      outs.push_back(head.Forward(tape, s.h));
    }
    return ConcatRows(outs);
  };
  auto input_result = CheckGradients(unroll, inputs);
  EXPECT_TRUE(input_result.ok) << input_result.worst;
  ParameterList params = cell.Parameters();
  head.CollectParameters(&params);
  auto param_result = CheckParameterGradients(
      [&](Tape& tape) {
        std::vector<Var> xs;
        for (const Matrix& m : inputs) xs.push_back(tape.Constant(m));
        return unroll(tape, xs);
      },
      params);
  EXPECT_TRUE(param_result.ok) << param_result.worst;
}

// Piecewise-linear activations have kinks; a small step keeps the differences on one side.
GradientCheckOptions KinkSafe() { return GradientCheckOptions{.step = 1e-3f}; }

TEST(MlpTest, PriorShapedNetworkHasReferenceLayoutAndCorrectGradients) {
  // The SPiRL prior: Linear+LeakyReLU, then Linear(no bias)+BatchNorm+LeakyReLU, then Linear.
  Rng rng(9);
  MlpSpec spec{.input = 5,
               .hidden = {8, 8, 8},
               .output = 4,
               .activation = Activation::kLeakyRelu,
               .leaky_slope = 0.2f,
               .batch_norm_from = 1};
  Mlp mlp("prior", spec, &rng);
  ParameterList params = mlp.Parameters();
  std::vector<std::string> names;
  for (auto* p : params) names.push_back(p->name);
  EXPECT_EQ(names, (std::vector<std::string>{"prior/linear0/weight", "prior/linear0/bias",
                                             "prior/linear1/weight", "prior/norm1/gamma",
                                             "prior/norm1/beta", "prior/linear2/weight",
                                             "prior/norm2/gamma", "prior/norm2/beta",
                                             "prior/linear3/weight", "prior/linear3/bias"}));
  EXPECT_EQ(mlp.Buffers().size(), 4u);
  Matrix x = rng.NormalMatrix(5, 7);
  for (bool training : {true, false}) {
    auto result = CheckParameterGradients(
        [&](Tape& t) { return mlp.Forward(t, t.Constant(x), training); }, params, KinkSafe());
    EXPECT_TRUE(result.ok) << (training ? "training: " : "eval: ") << result.worst;
  }
}

TEST(MlpTest, CriticShapedNetworkGradientsMatchFiniteDifferences) {
  Rng rng(10);
  Mlp mlp("critic", MlpSpec{.input = 6, .hidden = {16, 16}, .output = 1}, &rng);
  Matrix x = rng.NormalMatrix(6, 5);
  auto result = CheckGradients(
      [&](Tape& t, const std::vector<Var>& v) { return mlp.Forward(t, v[0], false); }, {x},
      KinkSafe());
  EXPECT_TRUE(result.ok) << result.worst;
  auto param_result = CheckParameterGradients(
      [&](Tape& t) { return mlp.Forward(t, t.Constant(x), false); }, mlp.Parameters(), KinkSafe());
  EXPECT_TRUE(param_result.ok) << param_result.worst;
}

}  // namespace
}  // namespace spirl::nn

namespace spirl::nn {
namespace {

TEST(LstmFusedOpsTest, FusedStepGradientsMatchFiniteDifferences) {
  Rng rng(20);
  const Matrix gates = rng.NormalMatrix(8, 7), w_hidden = rng.NormalMatrix(8, 2) * 0.5f;
  const Matrix h = rng.NormalMatrix(2, 3), c = rng.NormalMatrix(2, 3);
  // Columns 2..4 of a wider input-gate matrix, with a previous state.
  auto with_state = CheckGradients(
      [](Tape&, const std::vector<Var>& v) {
        return LstmStepOp(v[0], 2, 3, v[1], LstmState{v[2], v[3], false});
      },
      {gates, w_hidden, h, c});
  EXPECT_TRUE(with_state.ok) << with_state.worst;
  // From the zero state (no recurrent product, no forget path).
  auto from_zero = CheckGradients(
      [](Tape& t, const std::vector<Var>& v) {
        LstmState zero{t.Constant(Matrix::Zero(2, 7)), t.Constant(Matrix::Zero(2, 7)), true};
        return LstmStepOp(v[0], 0, 7, v[1], zero);
      },
      {gates, w_hidden});
  EXPECT_TRUE(from_zero.ok) << from_zero.worst;
}

TEST(LstmCellTest, ZeroStateShortcutMatchesAnExplicitZeroState) {
  Rng rng(21);
  LstmCell cell("lstm", 3, 4, &rng);
  Tape tape;
  Var x = tape.Constant(rng.NormalMatrix(3, 2));
  LstmState fast = cell.Step(tape, x, cell.ZeroState(tape, 2));
  LstmState explicit_zero{tape.Constant(Matrix::Zero(4, 2)), tape.Constant(Matrix::Zero(4, 2)),
                          /*zero=*/false};
  LstmState slow = cell.Step(tape, x, explicit_zero);
  EXPECT_TRUE(fast.h.value().isApprox(slow.h.value()));
  EXPECT_TRUE(fast.c.value().isApprox(slow.c.value()));
}

TEST(LstmCellTest, FoldedInputProjectionEqualsLinearThenStep) {
  Rng rng(22);
  LstmCell cell("lstm", 5, 4, &rng);
  Linear pre("pre", 2, 5, true, &rng);
  pre.bias().value = rng.NormalMatrix(5, 1);
  Tape tape;
  Var u = tape.Constant(rng.NormalMatrix(2, 3));
  LstmState s0 = cell.ZeroState(tape, 3);
  LstmState a = cell.Step(tape, pre.Forward(tape, u), s0);
  a = cell.Step(tape, pre.Forward(tape, u), a);
  FoldedLstmInput folded = cell.FoldInput(tape, tape.Param(&pre.weight()), tape.Param(&pre.bias()));
  Var gates = Affine(folded.weight, u, folded.bias);
  LstmState b = cell.StepFromInputGates(tape, gates, 0, 3, s0);
  b = cell.StepFromInputGates(tape, gates, 0, 3, b);
  EXPECT_TRUE(a.h.value().isApprox(b.h.value(), 1e-5f));
  EXPECT_TRUE(a.c.value().isApprox(b.c.value(), 1e-5f));
}

}  // namespace
}  // namespace spirl::nn
