// Tests of the tape distributions (common/nn/distributions): closed forms computed independently
// in double, Monte-Carlo estimates, numerical change of variables, and finite-difference
// gradient checks of every differentiable quantity.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "common/nn/distributions/diag_gaussian.h"
#include "common/nn/distributions/gaussian_math.h"
#include "common/nn/distributions/gaussian_mixture.h"
#include "common/nn/distributions/sampled_kl.h"
#include "common/nn/distributions/tanh_gaussian.h"
#include "common/nn/gradient_check.h"
#include "common/nn/ops.h"
#include "common/nn/random.h"

namespace spirl::nn {
namespace {

constexpr double kPi = std::numbers::pi;

Matrix RandomMatrix(int rows, int cols, uint64_t seed, float scale = 1.0f) {
  Rng rng(seed);
  return rng.NormalMatrix(rows, cols) * scale;
}

Matrix UniformMatrix(int rows, int cols, uint64_t seed, float lo, float hi) {
  Rng rng(seed);
  return rng.UniformMatrix(rows, cols, lo, hi);
}

// log N(x; m, s^2) of one scalar, in double.
double NormalLogDensity(double x, double m, double log_s) {
  const double s = std::exp(log_s);
  const double w = (x - m) / s;
  return -0.5 * w * w - log_s - 0.5 * std::log(2.0 * kPi);
}

// Sum over latent dims of column b, in double.
double ColumnLogDensity(const Matrix& mean, const Matrix& log_std, const Matrix& x, int b) {
  double total = 0.0;
  for (int i = 0; i < mean.rows(); ++i)
    total += NormalLogDensity(x(i, b), mean(i, b), log_std(i, b));
  return total;
}

double LogSumExp(const std::vector<double>& v) {
  double max = v[0];
  for (double x : v) max = std::max(max, x);
  double s = 0.0;
  for (double x : v) s += std::exp(x - max);
  return max + std::log(s);
}

void ExpectGradientsMatch(const TapeProgram& program, const std::vector<Matrix>& inputs) {
  const GradientCheckResult result = CheckGradients(program, inputs);
  EXPECT_TRUE(result.ok) << result.worst << " (max abs error " << result.max_abs_error << ")";
}

// --- DiagGaussian ---

TEST(DiagGaussianTest, LogProbMatchesClosedFormDensityComputedInDouble) {
  const Matrix mean = RandomMatrix(4, 6, 1);
  const Matrix log_std = UniformMatrix(4, 6, 2, -1.5f, 1.0f);
  const Matrix x = RandomMatrix(4, 6, 3, 2.0f);
  Tape tape;
  const DiagGaussian g{tape.Constant(mean), tape.Constant(log_std)};
  const Var lp = g.LogProb(tape.Constant(x));
  ASSERT_EQ(lp.rows(), 1);
  ASSERT_EQ(lp.cols(), 6);
  for (int b = 0; b < 6; ++b) {
    const double expected = ColumnLogDensity(mean, log_std, x, b);
    EXPECT_NEAR(lp.value()(0, b), expected, 1e-5 * (1.0 + std::abs(expected))) << "column " << b;
  }
}

TEST(DiagGaussianTest, LogProbAtTheMeanOfAUnitGaussianIsMinusHalfDLog2Pi) {
  Tape tape;
  const DiagGaussian g = DiagGaussian::StandardNormal(tape, 3, 1);
  const Var lp = g.LogProb(tape.Constant(Matrix::Zero(3, 1)));
  EXPECT_NEAR(lp.scalar(), -1.5 * std::log(2.0 * kPi), 1e-6);  // -2.7568155996
}

TEST(DiagGaussianTest, EntropyMatchesClosedForm) {
  const Matrix mean = RandomMatrix(5, 4, 4);
  const Matrix log_std = UniformMatrix(5, 4, 5, -3.0f, 2.0f);
  Tape tape;
  const DiagGaussian g{tape.Constant(mean), tape.Constant(log_std)};
  const Var h = g.Entropy();
  ASSERT_EQ(h.rows(), 1);
  for (int b = 0; b < 4; ++b) {
    double expected = 0.0;  // sum_i 0.5 log(2 pi e sigma_i^2)
    for (int i = 0; i < 5; ++i) {
      const double s = std::exp(static_cast<double>(log_std(i, b)));
      expected += 0.5 * std::log(2.0 * kPi * std::numbers::e * s * s);
    }
    EXPECT_NEAR(h.value()(0, b), expected, 1e-5 * (1.0 + std::abs(expected)));
  }
}

TEST(DiagGaussianTest, EntropyEqualsMonteCarloNegativeLogProb) {
  Tape tape;
  const DiagGaussian g{tape.Constant(Matrix::Constant(2, 1, 0.3f)),
                       tape.Constant((Matrix(2, 1) << -0.5f, 0.7f).finished())};
  Rng rng(6);
  const int n = 50000;
  double sum = 0.0;
  for (int s = 0; s < n; ++s) sum -= g.LogProb(g.Sample(tape, &rng)).scalar();
  // Var(-log p) = d / 2 for a Gaussian, so the standard error is sqrt(1 / n) ~ 0.0045.
  EXPECT_NEAR(sum / n, g.Entropy().scalar(), 0.02);
}

TEST(DiagGaussianTest, SampleIsMeanPlusStdTimesNoise) {
  const Matrix mean = RandomMatrix(3, 2, 7);
  const Matrix log_std = UniformMatrix(3, 2, 8, -1.0f, 1.0f);
  const Matrix eps = RandomMatrix(3, 2, 9);
  Tape tape;
  const DiagGaussian g{tape.Constant(mean), tape.Constant(log_std)};
  const Matrix sample = g.SampleWithNoise(eps).value();
  const Matrix expected = mean + (log_std.array().exp() * eps.array()).matrix();
  EXPECT_TRUE(sample.isApprox(expected, 1e-6f));

  // Sample() draws eps from the rng, in column-major order.
  Rng a(10), b(10);
  const Matrix drawn = g.Sample(tape, &a).value();
  EXPECT_TRUE(drawn.isApprox(g.SampleWithNoise(b.NormalMatrix(3, 2)).value()));
}

TEST(DiagGaussianTest, SamplesHaveTheRequestedMeanAndStd) {
  const int n = 40000;
  Tape tape;
  const DiagGaussian g{tape.Constant(Matrix::Constant(1, n, 1.5f)),
                       tape.Constant(Matrix::Constant(1, n, std::log(0.5f)))};
  Rng rng(11);
  const Matrix x = g.Sample(tape, &rng).value();
  const double mean = x.cast<double>().mean();
  const double var = (x.cast<double>().array() - mean).square().sum() / (n - 1);
  EXPECT_NEAR(mean, 1.5, 0.01);            // standard error 0.0025
  EXPECT_NEAR(std::sqrt(var), 0.5, 0.01);  // standard error ~0.0018
}

TEST(DiagGaussianTest, FromMeanLogStdSplitsTopAndBottomHalvesAndClampsLogStd) {
  Matrix stacked(4, 3);
  stacked << 0.1f, 0.2f, 0.3f,  //
      -0.1f, -0.2f, -0.3f,      //
      -20.0f, 0.5f, 5.0f,       //
      -10.0f, 2.0f, 1.9f;
  Tape tape;
  const Var in = tape.Input(stacked);
  const DiagGaussian g = DiagGaussian::FromMeanLogStd(in);
  EXPECT_EQ(g.latent_dim(), 2);
  EXPECT_EQ(g.batch(), 3);
  EXPECT_TRUE(g.mean.value().isApprox(stacked.topRows(2)));
  Matrix expected_log_std(2, 3);
  expected_log_std << -10.0f, 0.5f, 2.0f,  //
      -10.0f, 2.0f, 1.9f;
  EXPECT_EQ(g.log_std.value(), expected_log_std);

  // Gradient flows to the unclamped log-std entries only (bounds inclusive, as torch.clamp).
  tape.Backward(Sum(g.log_std));
  Matrix expected_grad = Matrix::Ones(4, 3);
  expected_grad.topRows(2).setZero();
  expected_grad(2, 0) = 0.0f;  // -20 clamped up
  expected_grad(2, 2) = 0.0f;  // 5 clamped down
  EXPECT_EQ(in.grad(), expected_grad);
}

TEST(DiagGaussianTest, LogStdBoundsAreConfigurable) {
  Tape tape;
  const Var mean = tape.Constant(Matrix::Zero(1, 3));
  const Var raw = tape.Constant((Matrix(1, 3) << -3.0f, 0.0f, 3.0f).finished());
  const DiagGaussian g = DiagGaussian::FromParts(mean, raw, LogStdBounds{-1.0f, 0.5f});
  EXPECT_EQ(g.log_std.value(), (Matrix(1, 3) << -1.0f, 0.0f, 0.5f).finished());
}

TEST(DiagGaussianTest, KlOfADistributionWithItselfIsZero) {
  Tape tape;
  const DiagGaussian q{tape.Constant(RandomMatrix(6, 5, 12)),
                       tape.Constant(UniformMatrix(6, 5, 13, -5.0f, 2.0f))};
  const Var kl = KlDivergence(q, q);
  ASSERT_EQ(kl.rows(), 1);
  ASSERT_EQ(kl.cols(), 5);
  EXPECT_LT(kl.value().cwiseAbs().maxCoeff(), 1e-5f);
}

TEST(DiagGaussianTest, AnalyticKlMatchesClosedFormInDouble) {
  const Matrix mq = RandomMatrix(3, 4, 14), mp = RandomMatrix(3, 4, 15);
  const Matrix lq = UniformMatrix(3, 4, 16, -1.0f, 1.0f), lp = UniformMatrix(3, 4, 17, -1.0f, 1.0f);
  Tape tape;
  const Var kl = KlDivergence(DiagGaussian{tape.Constant(mq), tape.Constant(lq)},
                              DiagGaussian{tape.Constant(mp), tape.Constant(lp)});
  for (int b = 0; b < 4; ++b) {
    double expected = 0.0;  // log(sp/sq) + (sq^2 + (mq-mp)^2) / (2 sp^2) - 1/2
    for (int i = 0; i < 3; ++i) {
      const double sq = std::exp(double{lq(i, b)}), sp = std::exp(double{lp(i, b)});
      const double d = double{mq(i, b)} - mp(i, b);
      expected += std::log(sp / sq) + (sq * sq + d * d) / (2.0 * sp * sp) - 0.5;
    }
    EXPECT_NEAR(kl.value()(0, b), expected, 1e-5 * (1.0 + expected));
  }
}

TEST(DiagGaussianTest, AnalyticKlMatchesMonteCarloEstimate) {
  const Matrix mq = RandomMatrix(3, 3, 18, 0.5f), mp = RandomMatrix(3, 3, 19, 0.5f);
  const Matrix lq = UniformMatrix(3, 3, 20, -0.5f, 0.3f), lp = UniformMatrix(3, 3, 21, -0.3f, 0.5f);
  Tape tape;
  const Var kl = KlDivergence(DiagGaussian{tape.Constant(mq), tape.Constant(lq)},
                              DiagGaussian{tape.Constant(mp), tape.Constant(lp)});
  Rng rng(22);
  const int n = 200000;
  for (int b = 0; b < 3; ++b) {
    double sum = 0.0, sum_sq = 0.0;
    Matrix x(3, 1);
    for (int s = 0; s < n; ++s) {
      double term = 0.0;
      for (int i = 0; i < 3; ++i) {
        const double xi = mq(i, b) + std::exp(double{lq(i, b)}) * rng.Normal();
        term += NormalLogDensity(xi, mq(i, b), lq(i, b)) - NormalLogDensity(xi, mp(i, b), lp(i, b));
      }
      sum += term;
      sum_sq += term * term;
    }
    const double estimate = sum / n;
    const double standard_error = std::sqrt((sum_sq / n - estimate * estimate) / n);
    EXPECT_NEAR(kl.value()(0, b), estimate, 5.0 * standard_error + 1e-4) << "column " << b;
  }
}

TEST(DiagGaussianTest, KlToStandardNormalEqualsKlToAnExplicitStandardGaussian) {
  Tape tape;
  const DiagGaussian q{tape.Constant(RandomMatrix(10, 7, 23)),
                       tape.Constant(UniformMatrix(10, 7, 24, -10.0f, 2.0f))};
  const Var direct = KlToStandardNormal(q);
  const Var explicit_kl = KlDivergence(q, DiagGaussian::StandardNormal(tape, 10, 7));
  ASSERT_EQ(direct.rows(), 1);
  ASSERT_EQ(direct.cols(), 7);
  EXPECT_TRUE(direct.value().isApprox(explicit_kl.value(), 1e-5f));
}

TEST(DiagGaussianTest, DetachedBlocksGradients) {
  Tape tape;
  const Var m = tape.Input(RandomMatrix(2, 3, 25));
  const Var s = tape.Input(RandomMatrix(2, 3, 26, 0.3f));
  const DiagGaussian q = DiagGaussian{m, s}.Detached();
  tape.Backward(Sum(q.LogProb(tape.Constant(RandomMatrix(2, 3, 27)))));
  EXPECT_EQ(m.grad().size(), 0);
  EXPECT_EQ(s.grad().size(), 0);
}

TEST(DiagGaussianTest, GradientsOfLogProbMatchFiniteDifferences) {
  ExpectGradientsMatch(
      [](Tape&, const std::vector<Var>& v) {
        return DiagGaussian{v[0], v[1]}.LogProb(v[2]);
      },
      {RandomMatrix(3, 4, 28), UniformMatrix(3, 4, 29, -0.5f, 0.5f), RandomMatrix(3, 4, 30)});
}

TEST(DiagGaussianTest, GradientsOfEntropyAndSampleMatchFiniteDifferences) {
  ExpectGradientsMatch(
      [](Tape&, const std::vector<Var>& v) {
        return DiagGaussian{v[0], v[1]}.Entropy();
      },
      {RandomMatrix(3, 4, 31), RandomMatrix(3, 4, 32, 0.5f)});
  const Matrix eps = RandomMatrix(3, 4, 33);
  ExpectGradientsMatch(
      [eps](Tape&, const std::vector<Var>& v) {
        return DiagGaussian{v[0], v[1]}.SampleWithNoise(eps);
      },
      {RandomMatrix(3, 4, 34), RandomMatrix(3, 4, 35, 0.5f)});
}

TEST(DiagGaussianTest, GradientsOfKlMatchFiniteDifferences) {
  ExpectGradientsMatch(
      [](Tape&, const std::vector<Var>& v) {
        return KlDivergence(DiagGaussian{v[0], v[1]}, DiagGaussian{v[2], v[3]});
      },
      {RandomMatrix(3, 4, 36), UniformMatrix(3, 4, 37, -0.5f, 0.5f), RandomMatrix(3, 4, 38),
       UniformMatrix(3, 4, 39, -0.5f, 0.5f)});
  ExpectGradientsMatch(
      [](Tape&, const std::vector<Var>& v) {
        return KlToStandardNormal(DiagGaussian{v[0], v[1]});
      },
      {RandomMatrix(3, 4, 40), UniformMatrix(3, 4, 41, -0.5f, 0.5f)});
}

TEST(DiagGaussianTest, PlainEigenFormulasAgreeWithTheTape) {
  const Matrix mean = RandomMatrix(3, 5, 42), log_std = UniformMatrix(3, 5, 43, -1.0f, 1.0f);
  const Matrix x = RandomMatrix(3, 5, 44);
  Tape tape;
  const DiagGaussian g{tape.Constant(mean), tape.Constant(log_std)};
  EXPECT_TRUE(GaussianLogProb(mean, log_std, x).isApprox(g.LogProb(tape.Constant(x)).value()));
  EXPECT_TRUE(GaussianEntropy(log_std).isApprox(g.Entropy().value()));
  Rng a(45), b(45);
  EXPECT_TRUE(GaussianSample(mean, log_std, &a).isApprox(g.Sample(tape, &b).value()));
  EXPECT_EQ(ClampLogStd((Matrix(1, 3) << -11.0f, 0.0f, 3.0f).finished(), {}),
            (Matrix(1, 3) << -10.0f, 0.0f, 2.0f).finished());
}

// --- TanhGaussian ---

TEST(TanhGaussianTest, SampleSquashesThePreTanhSampleIntoTheScaledInterval) {
  Tape tape;
  const TanhGaussian d{DiagGaussian{tape.Constant(RandomMatrix(4, 50, 46, 3.0f)),
                                    tape.Constant(Matrix::Constant(4, 50, 1.0f))}};
  Rng rng(47);
  const TanhSample s = d.Sample(tape, &rng);
  EXPECT_TRUE(s.z.value().isApprox(2.0f * s.u.value().array().tanh().matrix()));
  EXPECT_LE(s.z.value().cwiseAbs().maxCoeff(), 2.0f);
  EXPECT_TRUE(d.Mode().value().isApprox(2.0f * d.base.mean.value().array().tanh().matrix()));
}

TEST(TanhGaussianTest, LogProbMatchesDensityFromFiniteDifferencesOfTheCdf) {
  // 1-D: P(z <= t) = Phi((atanh(t / c) - m) / s), so p(z) ~ (F(z + h) - F(z - h)) / 2h.
  const double m = 0.4, log_s = -0.3, c = 2.0;
  auto cdf = [&](double t) {
    const double u = std::atanh(t / c);
    return 0.5 * std::erfc(-(u - m) / (std::exp(log_s) * std::sqrt(2.0)));
  };
  const std::vector<float> us = {-1.7f, -0.6f, 0.0f, 0.35f, 1.1f, 2.2f};
  Tape tape;
  const int n = static_cast<int>(us.size());
  const TanhGaussian d{
      DiagGaussian{tape.Constant(Matrix::Constant(1, n, static_cast<float>(m))),
                   tape.Constant(Matrix::Constant(1, n, static_cast<float>(log_s)))},
      static_cast<float>(c)};
  const Matrix u = Eigen::Map<const Matrix>(us.data(), 1, n);
  const Var lp = d.LogProbFromPreTanh(tape.Constant(u));
  for (int b = 0; b < n; ++b) {
    const double z = c * std::tanh(static_cast<double>(us[b]));
    const double h = 1e-5 * (c - std::abs(z));
    const double density = (cdf(z + h) - cdf(z - h)) / (2.0 * h);
    EXPECT_NEAR(lp.value()(0, b), std::log(density), 1e-4) << "u = " << us[b];
  }
}

TEST(TanhGaussianTest, LogProbMatchesChangeOfVariablesWithFiniteDifferenceJacobian) {
  const Matrix mean = RandomMatrix(3, 5, 48), log_std = UniformMatrix(3, 5, 49, -1.0f, 0.5f);
  const Matrix u = RandomMatrix(3, 5, 50, 1.5f);
  const float c = 2.0f;
  Tape tape;
  const TanhGaussian d{DiagGaussian{tape.Constant(mean), tape.Constant(log_std)}, c};
  const Var lp = d.LogProbFromPreTanh(tape.Constant(u));
  for (int b = 0; b < 5; ++b) {
    double expected = ColumnLogDensity(mean, log_std, u, b);
    for (int i = 0; i < 3; ++i) {  // the Jacobian is diagonal
      const double h = 1e-6, ui = u(i, b);
      const double dz_du = (c * std::tanh(ui + h) - c * std::tanh(ui - h)) / (2.0 * h);
      expected -= std::log(dz_du);
    }
    EXPECT_NEAR(lp.value()(0, b), expected, 1e-4 * (1.0 + std::abs(expected))) << "column " << b;
  }
}

TEST(TanhGaussianTest, LogAbsDetJacobianStaysFiniteForLargePreTanhValues) {
  // In float, 1 - tanh(12)^2 rounds to 0, so log(1 - tanh^2) would be -inf. The stable form
  // gives log c + 2 log 2 - 2|u| + O(e^{-2|u|}).
  Tape tape;
  const TanhGaussian d{DiagGaussian::StandardNormal(tape, 1, 4)};
  const Matrix u = (Matrix(1, 4) << -40.0f, -12.0f, 12.0f, 40.0f).finished();
  const Var j = d.LogAbsDetJacobian(tape.Constant(u));
  for (int b = 0; b < 4; ++b) {
    const double expected = std::log(2.0) + 2.0 * std::log(2.0) - 2.0 * std::abs(u(0, b));
    ASSERT_TRUE(std::isfinite(j.value()(0, b)));
    EXPECT_NEAR(j.value()(0, b), expected, 1e-4 * std::abs(expected));
  }
  EXPECT_TRUE(std::isinf(std::log(1.0f - std::pow(std::tanh(12.0f), 2.0f))));  // the naive form
}

TEST(TanhGaussianTest, LogProbOfSquashedValueMatchesThePreTanhPath) {
  const Matrix mean = RandomMatrix(2, 6, 51), log_std = UniformMatrix(2, 6, 52, -1.0f, 0.5f);
  const Matrix u = RandomMatrix(2, 6, 53);
  Tape tape;
  const TanhGaussian d{DiagGaussian{tape.Constant(mean), tape.Constant(log_std)}};
  const Var u_var = tape.Constant(u);
  const Var from_u = d.LogProbFromPreTanh(u_var);
  const Var from_z = d.LogProb(d.Squash(u_var));
  EXPECT_TRUE(from_z.value().isApprox(from_u.value(), 1e-4f));
  EXPECT_TRUE(from_u.value().isApprox(TanhGaussianLogProb(mean, log_std, u, 2.0f), 1e-5f));
  // At the boundary the inversion is clipped rather than infinite.
  const Var edge = d.LogProb(tape.Constant(Matrix::Constant(2, 6, 2.0f)));
  EXPECT_TRUE(edge.value().allFinite());
}

TEST(TanhGaussianTest, GradientsOfTanhLogProbMatchFiniteDifferences) {
  ExpectGradientsMatch(
      [](Tape&, const std::vector<Var>& v) {
        return TanhGaussian{DiagGaussian{v[0], v[1]}}.LogProbFromPreTanh(v[2]);
      },
      {RandomMatrix(3, 4, 54), UniformMatrix(3, 4, 55, -0.5f, 0.5f), RandomMatrix(3, 4, 56)});
  ExpectGradientsMatch(
      [](Tape&, const std::vector<Var>& v) {
        return TanhGaussian{DiagGaussian{v[0], v[1]}, 1.5f}.LogProb(v[2]);
      },
      {RandomMatrix(3, 4, 57), UniformMatrix(3, 4, 58, -0.5f, 0.5f),
       UniformMatrix(3, 4, 59, -1.0f, 1.0f)});
  // The full reparameterised path: log pi(z(eps)) as a function of mean and log-std.
  const Matrix eps = RandomMatrix(3, 4, 60);
  ExpectGradientsMatch(
      [eps](Tape&, const std::vector<Var>& v) {
        const TanhGaussian d{DiagGaussian{v[0], v[1]}};
        return d.LogProbFromPreTanh(d.SampleWithNoise(eps).u) +
               SumFeatures(d.SampleWithNoise(eps).z);
      },
      {RandomMatrix(3, 4, 61), UniformMatrix(3, 4, 62, -0.5f, 0.5f)});
}

// --- SampledKl ---

TEST(SampledKlTest, ConvergesToAnalyticKl) {
  const Matrix mq = RandomMatrix(4, 3, 63, 0.5f), mp = RandomMatrix(4, 3, 64, 0.5f);
  const Matrix lq = UniformMatrix(4, 3, 65, -0.5f, 0.2f), lp = UniformMatrix(4, 3, 66, -0.2f, 0.5f);
  Tape tape;
  const DiagGaussian q{tape.Constant(mq), tape.Constant(lq)};
  const DiagGaussian p{tape.Constant(mp), tape.Constant(lp)};
  const Matrix analytic = KlDivergence(q, p).value();
  Rng rng(67);
  const Matrix few = SampledKl(q, p, 10, &rng).value();
  const Matrix many = SampledKl(q, p, 20000, &rng).value();
  const double few_error = (few - analytic).cwiseAbs().maxCoeff();
  const double many_error = (many - analytic).cwiseAbs().maxCoeff();
  EXPECT_LT(many_error, 0.02 * (1.0 + analytic.maxCoeff())) << "analytic " << analytic;
  EXPECT_LT(many_error, few_error);
}

TEST(SampledKlTest, EqualsTheMeanOfLogRatiosOverTheGivenNoise) {
  const Matrix mq = RandomMatrix(2, 3, 68), mp = RandomMatrix(2, 3, 69);
  const Matrix lq = UniformMatrix(2, 3, 70, -0.5f, 0.5f), lp = UniformMatrix(2, 3, 71, -0.5f, 0.5f);
  const std::vector<Matrix> noise = {RandomMatrix(2, 3, 72), RandomMatrix(2, 3, 73),
                                     RandomMatrix(2, 3, 74)};
  Tape tape;
  const DiagGaussian q{tape.Constant(mq), tape.Constant(lq)};
  const DiagGaussian p{tape.Constant(mp), tape.Constant(lp)};
  const Var kl = SampledKlWithNoise(q, p, noise);
  for (int b = 0; b < 3; ++b) {
    double expected = 0.0;
    for (const Matrix& eps : noise) {
      const Matrix u = mq + (lq.array().exp() * eps.array()).matrix();
      expected += ColumnLogDensity(mq, lq, u, b) - ColumnLogDensity(mp, lp, u, b);
    }
    expected /= static_cast<double>(noise.size());
    EXPECT_NEAR(kl.value()(0, b), expected, 1e-4 * (1.0 + std::abs(expected)));
  }
  // KL(q || q) estimated with any noise is exactly zero.
  EXPECT_LT(SampledKlWithNoise(q, q, noise).value().cwiseAbs().maxCoeff(), 1e-5f);
}

TEST(SampledKlTest, AFunctionAndADistributionObjectGiveTheSameEstimate) {
  Tape tape;
  const DiagGaussian q{tape.Constant(RandomMatrix(3, 4, 75)),
                       tape.Constant(RandomMatrix(3, 4, 76, 0.3f))};
  const DiagGaussian p{tape.Constant(RandomMatrix(3, 4, 77)),
                       tape.Constant(RandomMatrix(3, 4, 78, 0.3f))};
  Rng a(79), b(79);
  const Var by_object = SampledKl(q, p, 10, &a);
  const Var by_function = SampledKl(
      q, [&p](const Var& x) { return p.LogProb(x); }, 10, &b);
  EXPECT_EQ(by_object.value(), by_function.value());
}

TEST(SampledKlTest, EstimateIsClampedAndClampingStopsTheGradient) {
  Tape tape;
  const Var mq = tape.Input(Matrix::Constant(2, 2, 0.0f));
  const DiagGaussian q{mq, tape.Constant(Matrix::Zero(2, 2))};
  // A far-away, narrow p makes log q - log p about 0.5 (40^2 + 1) e^20 >> 100 in one column.
  Matrix mp(2, 2);
  mp << 40.0f, 0.1f,  //
      0.0f, 0.0f;
  const DiagGaussian p{tape.Constant(mp), tape.Constant(Matrix::Constant(2, 2, -1.0f))};
  const std::vector<Matrix> noise = {RandomMatrix(2, 2, 80)};
  const Var clamped = SampledKlWithNoise(q, p, noise);
  const Var unclamped = SampledKlWithNoise(q, p, noise, KlClamp{.enabled = false});
  EXPECT_EQ(clamped.value()(0, 0), 100.0f);
  EXPECT_GT(unclamped.value()(0, 0), 100.0f);
  EXPECT_LT(clamped.value()(0, 1), 100.0f);
  EXPECT_EQ(clamped.value()(0, 1), unclamped.value()(0, 1));
  tape.Backward(Sum(clamped));
  EXPECT_EQ(mq.grad().col(0), Matrix::Zero(2, 1));
  EXPECT_NE(mq.grad().col(1), Matrix::Zero(2, 1));
  const Var custom =
      SampledKlWithNoise(q, p, noise, KlClamp{.enabled = true, .lo = -1.0f, .hi = 1.0f});
  EXPECT_LE(custom.value().maxCoeff(), 1.0f);
}

TEST(SampledKlTest, WorksWithAMixturePrior) {
  const int latent = 2, batch = 3, k = 3;
  const Matrix out = RandomMatrix(GaussianMixture::OutputRows(k, latent), batch, 81);
  const Matrix mq = RandomMatrix(latent, batch, 82),
               lq = UniformMatrix(latent, batch, 83, -0.5f, 0.3f);
  const std::vector<Matrix> noise = {RandomMatrix(latent, batch, 84),
                                     RandomMatrix(latent, batch, 85)};
  Tape tape;
  const GaussianMixture p = GaussianMixture::FromNetworkOutput(tape.Constant(out), k, latent);
  const DiagGaussian q{tape.Constant(mq), tape.Constant(lq)};
  const Var kl = SampledKlWithNoise(q, p, noise);
  for (int b = 0; b < batch; ++b) {
    double expected = 0.0;
    for (const Matrix& eps : noise) {
      const Matrix u = mq + (lq.array().exp() * eps.array()).matrix();
      std::vector<double> logits, terms;
      for (int c = 0; c < k; ++c) logits.push_back(out(2 * k * latent + c, b));
      const double log_norm = LogSumExp(logits);
      for (int c = 0; c < k; ++c) {
        const Matrix m = out.block(2 * c * latent, 0, latent, batch);
        const Matrix s =
            out.block(2 * c * latent + latent, 0, latent, batch).cwiseMax(-10.0f).cwiseMin(2.0f);
        terms.push_back(logits[c] - log_norm + ColumnLogDensity(m, s, u, b));
      }
      expected += ColumnLogDensity(mq, lq, u, b) - LogSumExp(terms);
    }
    expected /= 2.0;
    EXPECT_NEAR(kl.value()(0, b), expected, 1e-4 * (1.0 + std::abs(expected)));
  }
  Rng rng(86);
  EXPECT_TRUE(SampledKl(q, p, 10, &rng).value().allFinite());
}

TEST(SampledKlTest, GradientsWithFixedNoiseMatchFiniteDifferences) {
  const std::vector<Matrix> noise = {RandomMatrix(3, 4, 87), RandomMatrix(3, 4, 88),
                                     RandomMatrix(3, 4, 89)};
  ExpectGradientsMatch(
      [noise](Tape&, const std::vector<Var>& v) {
        return SampledKlWithNoise(DiagGaussian{v[0], v[1]}, DiagGaussian{v[2], v[3]}, noise);
      },
      {RandomMatrix(3, 4, 90), UniformMatrix(3, 4, 91, -0.5f, 0.5f), RandomMatrix(3, 4, 92),
       UniformMatrix(3, 4, 93, -0.5f, 0.5f)});
  ExpectGradientsMatch(
      [noise](Tape&, const std::vector<Var>& v) {
        return SampledKlWithNoise(DiagGaussian{v[0], v[1]},
                                  GaussianMixture::FromNetworkOutput(v[2], 2, 3), noise);
      },
      {RandomMatrix(3, 4, 94), UniformMatrix(3, 4, 95, -0.5f, 0.5f),
       RandomMatrix(GaussianMixture::OutputRows(2, 3), 4, 96, 0.5f)});
}

// --- GaussianMixture ---

TEST(GaussianMixtureTest, SingleComponentMixtureEqualsTheGaussian) {
  Matrix out(5, 4);  // latent 2: mean (2), log-std (2), one logit
  out.topRows(4) = RandomMatrix(4, 4, 97, 0.7f);
  out.row(4) = RandomMatrix(1, 4, 98, 3.0f);  // any logit: the weight is 1
  const Matrix x = RandomMatrix(2, 4, 99);
  Tape tape;
  const Var o = tape.Constant(out);
  const GaussianMixture mixture = GaussianMixture::FromNetworkOutput(o, 1, 2);
  const DiagGaussian gaussian = DiagGaussian::FromMeanLogStd(SliceRows(o, 0, 4));
  const Var xv = tape.Constant(x);
  EXPECT_TRUE(mixture.LogProb(xv).value().isApprox(gaussian.LogProb(xv).value(), 1e-5f));
  EXPECT_LT(mixture.LogWeights().value().cwiseAbs().maxCoeff(), 1e-6f);
}

TEST(GaussianMixtureTest, LogProbMatchesDirectDoublePrecisionSum) {
  const int k = 4, latent = 3, batch = 5;
  const Matrix out = RandomMatrix(GaussianMixture::OutputRows(k, latent), batch, 100);
  const Matrix x = RandomMatrix(latent, batch, 101, 1.5f);
  Tape tape;
  const GaussianMixture mixture = GaussianMixture::FromNetworkOutput(tape.Constant(out), k, latent);
  const Var lp = mixture.LogProb(tape.Constant(x));
  ASSERT_EQ(lp.rows(), 1);
  ASSERT_EQ(lp.cols(), batch);
  for (int b = 0; b < batch; ++b) {
    double weight_sum = 0.0, density = 0.0;
    for (int c = 0; c < k; ++c) weight_sum += std::exp(double{out(2 * k * latent + c, b)});
    for (int c = 0; c < k; ++c) {
      const Matrix m = out.block(2 * c * latent, 0, latent, batch);
      const Matrix s =
          out.block(2 * c * latent + latent, 0, latent, batch).cwiseMax(-10.0f).cwiseMin(2.0f);
      const double w = std::exp(double{out(2 * k * latent + c, b)}) / weight_sum;
      density += w * std::exp(ColumnLogDensity(m, s, x, b));
    }
    EXPECT_NEAR(lp.value()(0, b), std::log(density), 1e-5 * (1.0 + std::abs(std::log(density))));
  }
}

TEST(GaussianMixtureTest, LogProbIsFiniteWhereEveryComponentDensityUnderflows) {
  Tape tape;
  Matrix out(GaussianMixture::OutputRows(2, 1), 1);
  out << 0.0f, -3.0f, 1.0f, -3.0f, 0.0f, 0.0f;  // means 0 and 1, std e^-3, equal weights
  const GaussianMixture mixture = GaussianMixture::FromNetworkOutput(tape.Constant(out), 2, 1);
  const Var lp = mixture.LogProb(tape.Constant(Matrix::Constant(1, 1, 30.0f)));
  // Both densities are ~exp(-0.5 (29 e^3)^2) ~ exp(-170000): zero in float and double.
  const double s = std::exp(-3.0);
  const double expected = LogSumExp({std::log(0.5) + NormalLogDensity(30.0, 0.0, -3.0),
                                     std::log(0.5) + NormalLogDensity(30.0, 1.0, -3.0)});
  ASSERT_TRUE(std::isfinite(lp.scalar()));
  EXPECT_NEAR(lp.scalar(), expected, 1e-5 * std::abs(expected)) << "std " << s;
}

TEST(GaussianMixtureTest, SamplesPickComponentsByWeightAndLieNearTheChosenComponent) {
  const int batch = 20000;
  Matrix out(GaussianMixture::OutputRows(2, 1), batch);
  for (int b = 0; b < batch; ++b) {
    out.col(b) << -5.0f, std::log(0.1f), 5.0f, std::log(0.1f), 0.0f,
        std::log(3.0f);  // w = 1/4, 3/4
  }
  Tape tape;
  const GaussianMixture mixture = GaussianMixture::FromNetworkOutput(tape.Constant(out), 2, 1);
  Rng rng(102);
  std::vector<int> chosen;
  const Matrix z = mixture.Sample(tape, &rng, &chosen).value();
  int second = 0;
  for (int b = 0; b < batch; ++b) {
    second += chosen[b];
    EXPECT_NEAR(z(0, b), chosen[b] == 0 ? -5.0f : 5.0f, 0.7f) << "column " << b;
  }
  EXPECT_NEAR(static_cast<double>(second) / batch, 0.75, 0.015);  // standard error ~0.003
}

TEST(GaussianMixtureTest, SampleGradientReachesOnlyTheChosenComponent) {
  Tape tape;
  const Var out = tape.Input(RandomMatrix(GaussianMixture::OutputRows(2, 1), 2, 103));
  const GaussianMixture mixture = GaussianMixture::FromNetworkOutput(out, 2, 1);
  const Var z = mixture.SampleWith({1, 0}, Matrix::Constant(1, 2, 0.5f));
  tape.Backward(Sum(z));
  // Column 0 chose component 1 (rows 2-3), column 1 chose component 0 (rows 0-1).
  EXPECT_EQ(out.grad()(0, 0), 0.0f);
  EXPECT_EQ(out.grad()(2, 0), 1.0f);
  EXPECT_EQ(out.grad()(0, 1), 1.0f);
  EXPECT_EQ(out.grad()(2, 1), 0.0f);
  EXPECT_EQ(out.grad().bottomRows(2), Matrix::Zero(2, 2));  // no gradient to the logits
}

TEST(GaussianMixtureTest, DetachedKeepsValuesAndBlocksGradients) {
  Tape tape;
  const Var out = tape.Input(RandomMatrix(GaussianMixture::OutputRows(2, 2), 3, 106));
  const GaussianMixture mixture = GaussianMixture::FromNetworkOutput(out, 2, 2);
  const Var x = tape.Input(RandomMatrix(2, 3, 107));
  const Var lp = mixture.Detached().LogProb(x);
  EXPECT_EQ(lp.value(), mixture.LogProb(x).value());
  tape.Backward(Sum(lp));
  EXPECT_EQ(out.grad().size(), 0);
  EXPECT_EQ(x.grad().size(), 2 * 3);  // the point still gets its gradient
}

TEST(GaussianMixtureTest, GradientsOfLogProbMatchFiniteDifferences) {
  ExpectGradientsMatch(
      [](Tape&, const std::vector<Var>& v) {
        return GaussianMixture::FromNetworkOutput(v[0], 3, 2).LogProb(v[1]);
      },
      {RandomMatrix(GaussianMixture::OutputRows(3, 2), 4, 104, 0.5f), RandomMatrix(2, 4, 105)});
}

}  // namespace
}  // namespace spirl::nn
