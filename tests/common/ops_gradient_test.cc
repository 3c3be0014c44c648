// Finite-difference gradient checks for every op in common/nn/ops.h, and a proof that the
// checker catches a wrong backward pass.

#include <gtest/gtest.h>

#include "common/nn/gradient_check.h"
#include "common/nn/ops.h"
#include "common/nn/random.h"

namespace spirl::nn {
namespace {

Matrix RandomMatrix(int rows, int cols, uint64_t seed, float scale = 1.0f) {
  Rng rng(seed);
  return rng.NormalMatrix(rows, cols) * scale;
}

// Values bounded away from zero so kinks (ReLU, clamp, min) are not straddled by the step.
Matrix AwayFromZero(int rows, int cols, uint64_t seed) {
  Matrix m = RandomMatrix(rows, cols, seed);
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    float& v = m.data()[i];
    v = (v >= 0 ? 0.2f : -0.2f) + v;
  }
  return m;
}

void ExpectGradientsMatch(const TapeProgram& program, const std::vector<Matrix>& inputs) {
  GradientCheckResult result = CheckGradients(program, inputs);
  EXPECT_TRUE(result.ok) << result.worst << " (max abs error " << result.max_abs_error << ")";
}

TEST(OpsGradientTest, MatMulAndAffine) {
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return MatMul(v[0], v[1]); },
                       {RandomMatrix(3, 4, 1), RandomMatrix(4, 5, 2)});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Affine(v[0], v[1], v[2]); },
                       {RandomMatrix(3, 4, 3), RandomMatrix(4, 5, 4), RandomMatrix(3, 1, 5)});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Affine(v[0], v[1]); },
                       {RandomMatrix(3, 4, 6), RandomMatrix(4, 5, 7)});
}

TEST(OpsGradientTest, AddMatMul) {
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return AddMatMul(v[0], v[1], v[2]); },
                       {RandomMatrix(3, 5, 16), RandomMatrix(3, 4, 17), RandomMatrix(4, 5, 18)});
}

TEST(OpsGradientTest, BroadcastingArithmeticInEveryLayout) {
  const std::vector<std::pair<int, int>> second_shapes = {{3, 4}, {3, 1}, {1, 4}, {1, 1}};
  for (auto [r, c] : second_shapes) {
    SCOPED_TRACE("second operand " + std::to_string(r) + "x" + std::to_string(c));
    Matrix a = RandomMatrix(3, 4, 10);
    Matrix b = RandomMatrix(r, c, 11);
    Matrix positive_b = b.array().abs() + 0.5f;
    ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Add(v[0], v[1]); }, {a, b});
    ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Sub(v[0], v[1]); }, {a, b});
    ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Mul(v[0], v[1]); }, {a, b});
    ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Div(v[0], v[1]); },
                         {a, positive_b});
  }
}

TEST(OpsGradientTest, MinAndMaxRouteGradientToTheChosenOperand) {
  Matrix a = RandomMatrix(3, 4, 20);
  Matrix b = a.array() + AwayFromZero(3, 4, 21).array();  // never within the step of a
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Min(v[0], v[1]); }, {a, b});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Max(v[0], v[1]); }, {a, b});
}

TEST(OpsGradientTest, ScalarArithmetic) {
  Matrix a = RandomMatrix(2, 3, 30);
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Scale(v[0], -1.7f); }, {a});
  ExpectGradientsMatch(
      [](Tape&, const std::vector<Var>& v) { return AddScalar(v[0], 0.3f) * v[0]; }, {a});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return -v[0] * 2.0f; }, {a});
}

TEST(OpsGradientTest, ElementwiseNonlinearities) {
  Matrix x = AwayFromZero(4, 3, 40);
  Matrix positive = x.array().abs() + 0.1f;
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Relu(v[0]); }, {x});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return LeakyRelu(v[0], 0.2f); }, {x});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Tanh(v[0]); }, {x});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Sigmoid(v[0]); }, {x});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Exp(v[0]); }, {x});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Log(v[0]); }, {positive});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Square(v[0]); }, {x});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Softplus(v[0]); }, {x * 3.0f});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Clamp(v[0], -0.5f, 0.7f); },
                       {AwayFromZero(4, 3, 41) * 3.0f});
}

TEST(OpsGradientTest, OverlappingAndRepeatedSlicesAccumulate) {
  ExpectGradientsMatch(
      [](Tape&, const std::vector<Var>& v) {
        return Add(Square(SliceCols(v[0], 0, 3)),
                   Mul(SliceCols(v[0], 1, 3), SliceCols(v[0], 1, 3)));
      },
      {RandomMatrix(2, 5, 53)});
  ExpectGradientsMatch(
      [](Tape&, const std::vector<Var>& v) {
        return Mul(SliceRows(v[0], 0, 2), SliceRows(v[0], 1, 2));
      },
      {RandomMatrix(4, 3, 54)});
}

TEST(OpsGradientTest, ConcatAndSlice) {
  Matrix a = RandomMatrix(2, 3, 50), b = RandomMatrix(4, 3, 51), c = RandomMatrix(2, 5, 52);
  ExpectGradientsMatch(
      [](Tape&, const std::vector<Var>& v) {
        return Square(ConcatRows({v[0], v[1], v[0]}));
      },
      {a, b});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return SliceRows(v[0], 1, 2); }, {b});
  ExpectGradientsMatch(
      [](Tape&, const std::vector<Var>& v) {
        return Square(ConcatCols({v[0], v[1]}));
      },
      {a, c});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return SliceCols(v[0], 2, 3); }, {c});
}

TEST(OpsGradientTest, Reductions) {
  Matrix x = RandomMatrix(3, 5, 60);
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Sum(Square(v[0])); }, {x});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return Mean(Square(v[0])); }, {x});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return SumFeatures(Square(v[0])); },
                       {x});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return MeanFeatures(Square(v[0])); },
                       {x});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return SumBatch(Square(v[0])); },
                       {x});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return MeanBatch(Square(v[0])); },
                       {x});
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return LogSumExpFeatures(v[0]); },
                       {x * 3.0f});
}

TEST(OpsGradientTest, MseLossAgainstInputAndConstantTarget) {
  Matrix p = RandomMatrix(3, 4, 70), t = RandomMatrix(3, 4, 71);
  ExpectGradientsMatch([](Tape&, const std::vector<Var>& v) { return MseLoss(v[0], v[1]); },
                       {p, t});
  ExpectGradientsMatch(
      [t](Tape& tape, const std::vector<Var>& v) { return MseLoss(v[0], tape.Constant(t)); }, {p});
}

TEST(OpsGradientTest, StopGradientBlocksTheGradient) {
  Tape tape;
  Var x = tape.Input(RandomMatrix(2, 2, 80));
  Var y = Sum(Mul(StopGradient(x), x));  // d/dx = stopgrad(x), not 2x
  tape.Backward(y);
  EXPECT_TRUE(x.grad().isApprox(x.value()));
}

TEST(OpsGradientTest, ReusedNodeAccumulatesGradientFromEveryUse) {
  Tape tape;
  Var x = tape.Input(Matrix::Constant(1, 1, 3.0f));
  Var y = Add(Mul(x, x), Scale(x, 4.0f));  // y = x^2 + 4x, dy/dx = 2x + 4 = 10
  tape.Backward(y);
  EXPECT_FLOAT_EQ(x.grad()(0, 0), 10.0f);
}

TEST(GradientCheckerTest, DetectsAWrongSignInABackwardPass) {
  auto wrong_square = [](Tape& tape, const std::vector<Var>& v) {
    const Var& x = v[0];
    Matrix y = x.value().array().square();
    return tape.Record(std::move(y), {x}, [x](Tape& t, const Var& out) {
      t.AccumulateGrad(x, -2.0f * out.grad().cwiseProduct(x.value()));  // sign flipped
    });
  };
  EXPECT_FALSE(CheckGradients(wrong_square, {RandomMatrix(3, 3, 90)}).ok);
}

TEST(GradientCheckerTest, DetectsAMissingTermInABackwardPass) {
  auto wrong_product = [](Tape& tape, const std::vector<Var>& v) {
    const Var a = v[0], b = v[1];
    Matrix y = a.value().cwiseProduct(b.value());
    return tape.Record(std::move(y), {a, b}, [a, b](Tape& t, const Var& out) {
      t.AccumulateGrad(a, out.grad().cwiseProduct(b.value()));  // b's gradient is missing
    });
  };
  EXPECT_FALSE(CheckGradients(wrong_product, {RandomMatrix(2, 3, 91), RandomMatrix(2, 3, 92)}).ok);
}

TEST(TapeTest, ParametersAccumulateAcrossBackwardCallsUntilZeroed) {
  Parameter p("p", 1, 1);
  p.value(0, 0) = 2.0f;
  for (int i = 0; i < 2; ++i) {
    Tape tape;
    tape.Backward(Square(tape.Param(&p)));
  }
  EXPECT_FLOAT_EQ(p.grad(0, 0), 8.0f);  // 2 * (2 * 2)
  p.ZeroGrad();
  EXPECT_FLOAT_EQ(p.grad(0, 0), 0.0f);
}

TEST(TapeTest, FrozenParametersReceiveNoGradient) {
  Parameter p("p", 1, 1);
  p.value(0, 0) = 2.0f;
  p.trainable = false;
  Tape tape;
  Var y = Square(tape.Param(&p));
  EXPECT_FALSE(y.requires_grad());
  tape.Backward(y);
  EXPECT_TRUE(p.grad.size() == 0 || p.grad(0, 0) == 0.0f);
}

TEST(TapeTest, ClearedTapeIsReusable) {
  Tape tape;
  for (int i = 0; i < 3; ++i) {
    tape.Clear();
    Var x = tape.Input(Matrix::Constant(1, 1, static_cast<float>(i)));
    tape.Backward(Square(x));
    EXPECT_FLOAT_EQ(x.grad()(0, 0), 2.0f * i);
    EXPECT_EQ(tape.size(), 2);
  }
}

}  // namespace
}  // namespace spirl::nn
