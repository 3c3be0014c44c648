// Tests of common/optim: Adam and RAdam against an independent double-precision transcription
// of the PyTorch update rules and against hand-derived numbers, convergence on a quadratic,
// frozen parameters, exact resume from saved state, gradient clipping and Polyak averaging.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "common/nn/parameter.h"
#include "common/nn/random.h"
#include "common/optim/adam.h"
#include "common/optim/clip_grad_norm.h"
#include "common/optim/polyak.h"
#include "common/optim/radam.h"

namespace spirl::optim {
namespace {

using nn::Matrix;
using nn::Parameter;

// Straightforward double-precision transcription of torch.optim.Adam / RAdam for one tensor.
struct ReferenceOptimizer {
  bool radam = false;
  double lr = 1e-3, beta1 = 0.9, beta2 = 0.999, eps = 1e-8, weight_decay = 0.0;
  bool decoupled = false;
  int t = 0;
  Eigen::MatrixXd m = Eigen::MatrixXd(), v = Eigen::MatrixXd();  // created at the first step

  void Step(Eigen::MatrixXd* param, Eigen::MatrixXd grad) {
    if (m.size() == 0) {
      m = Eigen::MatrixXd::Zero(param->rows(), param->cols());
      v = m;
    }
    ++t;
    if (weight_decay != 0.0) {
      if (radam && decoupled) {
        *param *= 1.0 - lr * weight_decay;
      } else {
        grad += weight_decay * *param;
      }
    }
    m = beta1 * m + (1.0 - beta1) * grad;
    v = (beta2 * v.array() + (1.0 - beta2) * grad.array().square()).matrix();
    const double bc1 = 1.0 - std::pow(beta1, t), bc2 = 1.0 - std::pow(beta2, t);
    const Eigen::ArrayXXd m_hat = m.array() / bc1;
    if (!radam) {
      *param -= (lr * m_hat / ((v.array() / bc2).sqrt() + eps)).matrix();
      return;
    }
    const double rho_inf = 2.0 / (1.0 - beta2) - 1.0;
    const double rho_t = rho_inf - 2.0 * t * std::pow(beta2, t) / bc2;
    if (rho_t > 5.0) {
      const double r = std::sqrt((rho_t - 4.0) * (rho_t - 2.0) * rho_inf /
                                 ((rho_inf - 4.0) * (rho_inf - 2.0) * rho_t));
      *param -= (lr * m_hat * r * std::sqrt(bc2) / (v.array().sqrt() + eps)).matrix();
    } else {
      *param -= (lr * m_hat).matrix();
    }
  }
};

// A fixed, parameter-dependent gradient: g = a .* (p - c) + noise_t (a quadratic with jitter).
Matrix QuadraticGradient(const Matrix& p, const Matrix& a, const Matrix& c, nn::Rng* rng) {
  return (a.array() * (p - c).array()).matrix() + 0.1f * rng->NormalMatrix(p.rows(), p.cols());
}

std::unique_ptr<Parameter> MakeParam(const std::string& name, const Matrix& value) {
  auto p = std::make_unique<Parameter>(name, static_cast<int>(value.rows()),
                                       static_cast<int>(value.cols()));
  p->value = value;
  return p;
}

// Runs the optimiser and the double reference side by side for `steps` steps.
void ExpectMatchesReference(Optimizer* opt, Parameter* p, ReferenceOptimizer ref, int steps) {
  nn::Rng rng(7);
  const Matrix a = rng.UniformMatrix(p->value.rows(), p->value.cols(), 0.5f, 2.0f);
  const Matrix c = rng.NormalMatrix(p->value.rows(), p->value.cols());
  Eigen::MatrixXd expected = p->value.cast<double>();
  for (int s = 0; s < steps; ++s) {
    const Matrix g = QuadraticGradient(p->value, a, c, &rng);
    p->grad = g;
    opt->Step();
    ref.Step(&expected, g.cast<double>());
    const double err = (p->value.cast<double>() - expected).cwiseAbs().maxCoeff();
    ASSERT_LT(err, 2e-6 * (1.0 + expected.cwiseAbs().maxCoeff())) << "step " << s + 1;
    // Continue the reference from the float value so rounding does not accumulate.
    expected = p->value.cast<double>();
  }
}

TEST(OptimAdamTest, MatchesTheTorchUpdateRuleOverManySteps) {
  nn::Rng rng(1);
  auto p = MakeParam("w", rng.NormalMatrix(3, 2));
  Adam adam({p.get()}, AdamOptions{.lr = 1e-2});
  ExpectMatchesReference(&adam, p.get(), ReferenceOptimizer{.lr = 1e-2}, 50);
  EXPECT_EQ(adam.step_count(0), 50);
}

TEST(OptimAdamTest, MatchesTheTorchUpdateRuleWithWeightDecayAndLargeEps) {
  nn::Rng rng(2);
  auto p = MakeParam("w", rng.NormalMatrix(4, 1));
  const AdamOptions options{
      .lr = 3e-2, .beta1 = 0.8, .beta2 = 0.99, .eps = 1e-2, .weight_decay = 0.1};
  Adam adam({p.get()}, options);
  ExpectMatchesReference(
      &adam, p.get(),
      ReferenceOptimizer{.lr = 3e-2, .beta1 = 0.8, .beta2 = 0.99, .eps = 1e-2, .weight_decay = 0.1},
      30);
}

TEST(OptimAdamTest, FirstTwoStepsMatchHandDerivedValues) {
  // lr 0.1, betas (0.9, 0.999), eps 0.5 (large, so where eps is added matters), p0 = 1.
  // Step 1, g = 0.5: m = 0.05, v = 0.00025, m_hat = 0.5, v_hat = 0.25,
  //   p1 = 1 - 0.1 * 0.5 / (sqrt(0.25) + 0.5) = 0.95.
  //   (eps added before the bias correction would give 1 - 0.1 * 0.5 * 0.0316 / 0.516 = 0.9969.)
  // Step 2, g = -1: m = 0.9 * 0.05 - 0.1 = -0.055, m_hat = -0.055 / 0.19 = -0.28947368,
  //   v = 0.999 * 0.00025 + 0.001 = 0.00124975, v_hat = 0.00124975 / 0.001999 = 0.62518759,
  //   p2 = 0.95 + 0.1 * 0.28947368 / (0.79068805 + 0.5) = 0.97242786.
  auto p = MakeParam("w", Matrix::Constant(1, 1, 1.0f));
  Adam adam({p.get()}, AdamOptions{.lr = 0.1, .eps = 0.5});
  p->grad(0, 0) = 0.5f;
  adam.Step();
  EXPECT_NEAR(p->value(0, 0), 0.95, 1e-6);
  p->grad(0, 0) = -1.0f;
  adam.Step();
  EXPECT_NEAR(p->value(0, 0), 0.97242786, 1e-6);
}

TEST(OptimRAdamTest, MatchesTheTorchUpdateRuleOverManySteps) {
  nn::Rng rng(3);
  auto p = MakeParam("w", rng.NormalMatrix(3, 3));
  RAdam radam({p.get()}, RAdamOptions{.lr = 1e-2});
  ExpectMatchesReference(&radam, p.get(), ReferenceOptimizer{.radam = true, .lr = 1e-2}, 60);
}

TEST(OptimRAdamTest, MatchesTheTorchUpdateRuleWithBothWeightDecayModesAndLargeEps) {
  for (bool decoupled : {false, true}) {
    SCOPED_TRACE(decoupled ? "decoupled" : "L2");
    nn::Rng rng(4);
    auto p = MakeParam("w", rng.NormalMatrix(2, 3));
    RAdam radam({p.get()}, RAdamOptions{.lr = 2e-2,
                                        .beta2 = 0.98,
                                        .eps = 1e-2,
                                        .weight_decay = 0.05,
                                        .decoupled_weight_decay = decoupled});
    ExpectMatchesReference(&radam, p.get(),
                           ReferenceOptimizer{.radam = true,
                                              .lr = 2e-2,
                                              .beta2 = 0.98,
                                              .eps = 1e-2,
                                              .weight_decay = 0.05,
                                              .decoupled = decoupled},
                           40);
  }
}

TEST(OptimRAdamTest, FirstFiveStepsUseTheUnadaptedMomentumUpdate) {
  // beta2 = 0.999: rho_inf = 1999 and rho_t = 1, 1.9995, 2.9987, 3.9975, 4.9960, 5.9942, ...
  // so steps 1-5 are p -= lr * m_hat. With a constant g = 0.5, m_hat = 0.5 and lr = 0.1 every
  // step moves p by exactly 0.05: 1 -> 0.95 -> 0.90 -> 0.85 -> 0.80 -> 0.75.
  // Step 6 is rectified: r_6 = sqrt(1.99416 * 3.99416 * 1999 / (1995 * 1997 * 5.99416))
  //   = 0.0258211128, v_hat = 0.25, so p6 = 0.75 - 0.1 * 0.5 * r_6 / sqrt(0.25) = 0.7474178887.
  auto p = MakeParam("w", Matrix::Constant(1, 1, 1.0f));
  RAdam radam({p.get()}, RAdamOptions{.lr = 0.1});
  const std::vector<double> expected = {0.95, 0.90, 0.85, 0.80, 0.75, 0.7474178887};
  for (int t = 1; t <= 6; ++t) {
    EXPECT_EQ(radam.IsRectified(t), t == 6) << "rho_" << t << " = " << radam.Rho(t);
    p->grad(0, 0) = 0.5f;
    radam.Step();
    EXPECT_NEAR(p->value(0, 0), expected[t - 1], 1e-6) << "step " << t;
  }
  EXPECT_NEAR(radam.Rho(1), 1.0, 1e-9);
  EXPECT_NEAR(radam.Rho(6), 5.994163751655833, 1e-9);
}

TEST(OptimRAdamTest, UnadaptedStepsIgnoreTheGradientScale) {
  // Before rectification the step is lr * m_hat: a 1000x larger gradient moves 1000x further
  // (Adam would move the same distance).
  auto small = MakeParam("a", Matrix::Constant(1, 1, 0.0f));
  auto large = MakeParam("b", Matrix::Constant(1, 1, 0.0f));
  RAdam radam({small.get(), large.get()}, RAdamOptions{.lr = 1e-3});
  small->grad(0, 0) = 1e-3f;
  large->grad(0, 0) = 1.0f;
  radam.Step();
  EXPECT_NEAR(large->value(0, 0) / small->value(0, 0), 1000.0, 1e-2);
}

template <typename Opt, typename Options>
void ExpectMinimisesAQuadratic(const Options& options) {
  nn::Rng rng(5);
  auto p = MakeParam("w", rng.NormalMatrix(5, 2) * 3.0f);
  const Matrix a = rng.UniformMatrix(5, 2, 0.1f, 10.0f);
  const Matrix c = rng.NormalMatrix(5, 2);
  Opt opt({p.get()}, options);
  for (int s = 0; s < 3000; ++s) {
    p->grad = (a.array() * (p->value - c).array()).matrix();
    opt.Step();
  }
  EXPECT_LT((p->value - c).cwiseAbs().maxCoeff(), 1e-2f);
}

TEST(OptimAdamTest, MinimisingAQuadraticConverges) {
  ExpectMinimisesAQuadratic<Adam>(AdamOptions{.lr = 1e-2});
}

TEST(OptimRAdamTest, MinimisingAQuadraticConverges) {
  ExpectMinimisesAQuadratic<RAdam>(RAdamOptions{.lr = 1e-2});
}

template <typename Opt>
void ExpectFrozenParametersNeverChange() {
  auto trained = MakeParam("trained", Matrix::Constant(2, 2, 1.0f));
  auto frozen = MakeParam("frozen", Matrix::Constant(2, 2, 1.0f));
  frozen->trainable = false;
  Opt opt({trained.get(), frozen.get()}, {});
  for (int s = 0; s < 10; ++s) {
    trained->grad.setConstant(0.5f);
    frozen->grad.setConstant(0.5f);  // a stray gradient must still be ignored
    opt.Step();
  }
  EXPECT_EQ(frozen->value, Matrix::Constant(2, 2, 1.0f));
  EXPECT_NE(trained->value, Matrix::Constant(2, 2, 1.0f));
  EXPECT_EQ(opt.step_count(0), 10);
  EXPECT_EQ(opt.step_count(1), 0);
}

TEST(OptimAdamTest, FrozenParametersNeverChange) { ExpectFrozenParametersNeverChange<Adam>(); }
TEST(OptimRAdamTest, FrozenParametersNeverChange) { ExpectFrozenParametersNeverChange<RAdam>(); }

template <typename Opt>
void ExpectResumeFromSavedStateIsExact() {
  nn::Rng rng(6);
  const Matrix init_w = rng.NormalMatrix(3, 2), init_b = rng.NormalMatrix(3, 1);
  auto w = MakeParam("w", init_w), b = MakeParam("b", init_b);
  Opt original({w.get(), b.get()}, {});
  std::vector<Matrix> grads;
  for (int s = 0; s < 14; ++s) {
    grads.push_back(rng.NormalMatrix(3, 2));
    grads.push_back(rng.NormalMatrix(3, 1));
  }
  for (int s = 0; s < 7; ++s) {
    w->grad = grads[2 * s];
    b->grad = grads[2 * s + 1];
    original.Step();
  }
  // "Checkpoint": copy parameter values, every named state matrix and every named counter
  // into a fresh optimiser.
  auto w2 = MakeParam("w", w->value), b2 = MakeParam("b", b->value);
  Opt resumed({w2.get(), b2.get()}, {});
  const auto saved = original.State();
  const auto target = resumed.State();
  ASSERT_EQ(saved.size(), 4u);
  ASSERT_EQ(target.size(), saved.size());
  EXPECT_EQ(saved[0].first, "w/exp_avg");
  EXPECT_EQ(saved[1].first, "w/exp_avg_sq");
  EXPECT_EQ(saved[2].first, "b/exp_avg");
  for (size_t i = 0; i < saved.size(); ++i) {
    ASSERT_EQ(saved[i].first, target[i].first);
    *target[i].second = *saved[i].second;
  }
  const auto saved_steps = original.Counters();
  const auto target_steps = resumed.Counters();
  ASSERT_EQ(saved_steps.size(), 2u);
  ASSERT_EQ(target_steps.size(), 2u);
  EXPECT_EQ(saved_steps[0].name, "w/step");
  EXPECT_EQ(saved_steps[1].name, "b/step");
  for (size_t i = 0; i < saved_steps.size(); ++i) {
    ASSERT_EQ(saved_steps[i].name, target_steps[i].name);
    *target_steps[i].value = *saved_steps[i].value;
  }
  ASSERT_TRUE(resumed.ValidateState().ok());
  EXPECT_EQ(resumed.step_count(0), 7);
  for (int s = 7; s < 14; ++s) {
    w->grad = w2->grad = grads[2 * s];
    b->grad = b2->grad = grads[2 * s + 1];
    original.Step();
    resumed.Step();
  }
  EXPECT_EQ(w->value, w2->value);  // bitwise
  EXPECT_EQ(b->value, b2->value);
}

TEST(OptimAdamTest, ResumingFromSavedStateContinuesExactly) {
  ExpectResumeFromSavedStateIsExact<Adam>();
}
TEST(OptimRAdamTest, ResumingFromSavedStateContinuesExactly) {
  ExpectResumeFromSavedStateIsExact<RAdam>();
}

TEST(OptimStateTest, StepCountsAboveFloatPrecisionKeepCountingExactly) {
  // A loaded step count drives the bias correction: past float's exact range (2^24 + 1) and
  // past 32 bits the state keeps counting exactly.
  for (int64_t loaded : {int64_t{16777217}, (int64_t{1} << 32) + 1}) {
    auto p = MakeParam("w", Matrix::Zero(1, 1));
    Adam adam({p.get()});
    ASSERT_EQ(adam.Counters().size(), 1u);
    *adam.Counters()[0].value = loaded;
    ASSERT_TRUE(adam.ValidateState().ok());
    p->grad(0, 0) = 1.0f;
    adam.Step();
    EXPECT_EQ(adam.step_count(0), loaded + 1);
  }
}

TEST(OptimStateTest, ValidateStateRejectsMismatchedShapesAndNegativeSteps) {
  auto p = MakeParam("w", Matrix::Zero(2, 2));
  RAdam radam({p.get()});
  EXPECT_TRUE(radam.ValidateState().ok());
  *radam.State()[0].second = Matrix::Zero(3, 2);
  const Status status = radam.ValidateState();
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("w"), std::string::npos) << status.ToString();
  *radam.State()[0].second = Matrix::Zero(2, 2);
  *radam.Counters()[0].value = -1;
  const Status negative = radam.ValidateState();
  EXPECT_FALSE(negative.ok());
  EXPECT_NE(negative.message().find("w/step"), std::string::npos) << negative.ToString();
}

// Twelve fixed-seed steps on a 2 x 3 and a 3 x 1 parameter; the values of both, in order.
template <typename Opt, typename Options>
std::vector<float> TwelveFixedSeedSteps(const Options& options) {
  nn::Rng rng(11);
  Parameter w("w", 2, 3), b("b", 3, 1);
  w.value = rng.NormalMatrix(2, 3);
  b.value = rng.NormalMatrix(3, 1);
  Opt opt({&w, &b}, options);
  for (int s = 0; s < 12; ++s) {
    w.grad = rng.NormalMatrix(2, 3) + 0.5f * w.value;
    b.grad = rng.NormalMatrix(3, 1) * 3.0f;
    opt.Step();
  }
  std::vector<float> values(w.value.data(), w.value.data() + w.value.size());
  values.insert(values.end(), b.value.data(), b.value.data() + b.value.size());
  return values;
}

void ExpectWithinOneUlp(const std::vector<float>& got, const std::vector<float>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    const float up = std::nextafter(want[i], std::numeric_limits<float>::infinity());
    const float down = std::nextafter(want[i], -std::numeric_limits<float>::infinity());
    EXPECT_TRUE(got[i] == want[i] || got[i] == up || got[i] == down)
        << "value " << i << ": " << std::hexfloat << got[i] << " != " << want[i];
  }
}

TEST(OptimGoldenTest, FixedSeedUpdatesGiveThePreRefactorValues) {
  // Recorded with Adam and RAdam as they were before they shared MomentOptimizer (GCC 12,
  // Release: -O3 -march=x86-64-v3). Other optimisation levels contract a * b + c into FMAs
  // differently and round differently, so other builds skip this (bits are not portable).
#if !(defined(NDEBUG) && defined(__OPTIMIZE__) && defined(__FMA__)) || defined(__clang__)
  GTEST_SKIP() << "the recorded values are those of the optimised GCC (Release) build";
#endif
  ExpectWithinOneUlp(
      TwelveFixedSeedSteps<Adam>(AdamOptions{.lr = 1e-2}),
      {0x1.d34002p-4f, 0x1.032734p+1f, 0x1.78a75cp-1f, 0x1.bb00dap-5f, -0x1.fbceecp-5f,
       0x1.9b8334p-2f, 0x1.bb3d3ap-7f, 0x1.2925ap-1f, 0x1.26b1a6p-2f});
  const AdamOptions decayed{
      .lr = 3e-2, .beta1 = 0.8, .beta2 = 0.99, .eps = 1e-3, .weight_decay = 0.1};
  ExpectWithinOneUlp(
      TwelveFixedSeedSteps<Adam>(decayed),
      {0x1.e8bc8p-4f, 0x1.dbd64ap+0f, 0x1.45755ap-1f, -0x1.869fa6p-7f, -0x1.05cc5ep-8f,
       0x1.8f731cp-2f, 0x1.d99a8ap-6f, 0x1.3e5da8p-1f, 0x1.71e33cp-2f});
  // beta2 0.98: rho_t > 5 from step 6 on, so both RAdam branches run.
  ExpectWithinOneUlp(TwelveFixedSeedSteps<RAdam>(RAdamOptions{.lr = 1e-2, .beta2 = 0.98}),
                     {0x1.f91a94p-4f, 0x1.07e9p+1f, 0x1.82d2d2p-1f, 0x1.fd9182p-5f, -0x1.2ab298p-4f,
                      0x1.9b5132p-2f, 0x1.beac56p-7f, 0x1.30b10ap-1f, 0x1.50cd94p-2f});
  const std::vector<float> l2 = {0x1.0ca72p-3f,  0x1.04031ep+1f,  0x1.706f4ep-1f,
                                 0x1.0e911ap-5f, -0x1.547548p-5f, 0x1.9e7aeap-2f,
                                 0x1.8fd6dcp-6f, 0x1.42592ap-1f,  0x1.acd8e8p-2f};
  const std::vector<float> decoupled = {0x1.0b1108p-3f, 0x1.025cc6p+1f,  0x1.6e50d4p-1f,
                                        0x1.0d5968p-5f, -0x1.532b88p-5f, 0x1.9c317p-2f,
                                        0x1.8d6154p-6f, 0x1.40347p-1f,   0x1.a9de9p-2f};
  for (bool decouple : {false, true}) {
    SCOPED_TRACE(decouple ? "decoupled" : "L2");
    const RAdamOptions options{.lr = 2e-2,
                               .beta2 = 0.98,
                               .eps = 1e-2,
                               .weight_decay = 0.05,
                               .decoupled_weight_decay = decouple};
    ExpectWithinOneUlp(TwelveFixedSeedSteps<RAdam>(options), decouple ? decoupled : l2);
  }
}

TEST(OptimClipGradNormTest, ScalesGradientsToTheMaxNormAndReturnsThePreClipNorm) {
  auto a = MakeParam("a", Matrix::Zero(2, 1)), b = MakeParam("b", Matrix::Zero(1, 1));
  a->grad << 3.0f, 4.0f;
  b->grad << 12.0f;  // joint norm sqrt(9 + 16 + 144) = 13
  const double norm = ClipGradNorm({a.get(), b.get()}, 6.5);
  EXPECT_DOUBLE_EQ(norm, 13.0);
  const double coefficient = 6.5 / (13.0 + 1e-6);
  EXPECT_NEAR(a->grad(0, 0), 3.0 * coefficient, 1e-6);
  EXPECT_NEAR(a->grad(1, 0), 4.0 * coefficient, 1e-6);
  EXPECT_NEAR(b->grad(0, 0), 12.0 * coefficient, 1e-6);
  EXPECT_NEAR(GradNorm({a.get(), b.get()}), 6.5, 1e-5);
}

TEST(OptimClipGradNormTest, LeavesSmallGradientsUntouched) {
  auto a = MakeParam("a", Matrix::Zero(3, 1));
  a->grad << 0.1f, -0.2f, 0.3f;
  const Matrix before = a->grad;
  const double norm = ClipGradNorm({a.get()}, 1.0);
  EXPECT_NEAR(norm, std::sqrt(0.14), 1e-7);
  EXPECT_EQ(a->grad, before);
}

TEST(OptimClipGradNormTest, IgnoresFrozenParametersAndPropagatesNonFiniteNorms) {
  auto a = MakeParam("a", Matrix::Zero(1, 1)), frozen = MakeParam("f", Matrix::Zero(1, 1));
  frozen->trainable = false;
  a->grad << 2.0f;
  frozen->grad << 100.0f;
  EXPECT_NEAR(ClipGradNorm({a.get(), frozen.get()}, 1.0), 2.0, 1e-12);
  EXPECT_NEAR(a->grad(0, 0), 2.0 / (2.0 + 1e-6), 1e-7);
  EXPECT_EQ(frozen->grad(0, 0), 100.0f);

  // As torch with error_if_nonfinite = false: a non-finite norm poisons every gradient.
  auto b = MakeParam("b", Matrix::Zero(1, 1));
  a->grad << std::numeric_limits<float>::infinity();
  b->grad << 1.0f;
  EXPECT_TRUE(std::isinf(ClipGradNorm({a.get(), b.get()}, 1.0)));
  EXPECT_FALSE(std::isfinite(a->grad(0, 0)));
  EXPECT_EQ(b->grad(0, 0), 0.0f);  // scaled by 1 / inf
  a->grad << std::numeric_limits<float>::quiet_NaN();
  b->grad << 1.0f;
  EXPECT_TRUE(std::isnan(ClipGradNorm({a.get(), b.get()}, 1.0)));
  EXPECT_TRUE(std::isnan(b->grad(0, 0)));
}

TEST(OptimPolyakTest, BlendsOnlineIntoTarget) {
  auto target = MakeParam("t", Matrix::Constant(2, 1, 1.0f));
  auto online = MakeParam("o", Matrix::Constant(2, 1, 3.0f));
  target->trainable = false;  // target networks are frozen and still updated
  PolyakUpdate({target.get()}, {online.get()}, 0.25);
  EXPECT_EQ(target->value, Matrix::Constant(2, 1, 1.5f));
  EXPECT_EQ(online->value, Matrix::Constant(2, 1, 3.0f));
  PolyakUpdate({target.get()}, {online.get()}, 0.0);
  EXPECT_EQ(target->value, Matrix::Constant(2, 1, 1.5f));
  PolyakUpdate({target.get()}, {online.get()}, 1.0);
  EXPECT_EQ(target->value, Matrix::Constant(2, 1, 3.0f));
}

TEST(OptimPolyakTest, RepeatedUpdatesWithSacTauApproachTheOnlineValue) {
  auto target = MakeParam("t", Matrix::Constant(1, 1, 0.0f));
  auto online = MakeParam("o", Matrix::Constant(1, 1, 1.0f));
  for (int s = 0; s < 1000; ++s) PolyakUpdate({target.get()}, {online.get()}, 5e-3);
  EXPECT_NEAR(target->value(0, 0), 1.0 - std::pow(1.0 - 5e-3, 1000), 1e-4);  // 0.99334
}

TEST(OptimPolyakDeathTest, MismatchedShapesAbort) {
  auto target = MakeParam("t", Matrix::Zero(2, 1));
  auto online = MakeParam("o", Matrix::Zero(1, 2));
  EXPECT_DEATH(PolyakUpdate({target.get()}, {online.get()}, 0.5), "shape mismatch");
}

TEST(OptimizerTest, ZeroGradAndLearningRateAccessors) {
  auto p = MakeParam("w", Matrix::Zero(2, 2));
  p->grad.setConstant(3.0f);
  Adam adam({p.get()}, AdamOptions{.lr = 3e-4});
  EXPECT_DOUBLE_EQ(adam.lr(), 3e-4);
  adam.set_lr(1e-4);
  EXPECT_DOUBLE_EQ(adam.lr(), 1e-4);
  adam.ZeroGrad();
  EXPECT_EQ(p->grad, Matrix::Zero(2, 2));
}

}  // namespace
}  // namespace spirl::optim
