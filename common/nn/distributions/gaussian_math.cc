#include "common/nn/distributions/gaussian_math.h"

#include <cmath>

#include "common/status.h"

namespace spirl::nn {
namespace {

bool SameShape(const Matrix& a, const Matrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols();
}

// log(1 + e^x) without overflow.
float StableSoftplus(float x) { return std::max(x, 0.0f) + std::log1p(std::exp(-std::abs(x))); }

}  // namespace

Matrix ClampLogStd(const Matrix& log_std, const LogStdBounds& bounds) {
  SPIRL_CHECK(bounds.lo <= bounds.hi, "LogStdBounds needs lo <= hi");
  return log_std.cwiseMax(bounds.lo).cwiseMin(bounds.hi);
}

RowVector GaussianLogProb(const Matrix& mean, const Matrix& log_std, const Matrix& x) {
  SPIRL_CHECK(SameShape(mean, log_std) && SameShape(mean, x), "GaussianLogProb shapes differ");
  const auto z = (x - mean).array() * (-log_std.array()).exp();
  const float constant = static_cast<float>(0.5 * kLog2Pi);
  return (-0.5f * z.square() - log_std.array() - constant).matrix().colwise().sum();
}

RowVector GaussianEntropy(const Matrix& log_std) {
  const float constant = static_cast<float>(0.5 * (1.0 + kLog2Pi));
  return (log_std.array() + constant).matrix().colwise().sum();
}

RowVector GaussianKl(const Matrix& mean_q, const Matrix& log_std_q, const Matrix& mean_p,
                     const Matrix& log_std_p) {
  SPIRL_CHECK(
      SameShape(mean_q, log_std_q) && SameShape(mean_q, mean_p) && SameShape(mean_q, log_std_p),
      "GaussianKl shapes differ");
  const auto variance_ratio = (2.0f * (log_std_q - log_std_p).array()).exp();
  const auto scaled_diff = (mean_q - mean_p).array() * (-log_std_p.array()).exp();
  return (log_std_p.array() - log_std_q.array() + 0.5f * (variance_ratio + scaled_diff.square()) -
          0.5f)
      .matrix()
      .colwise()
      .sum();
}

Matrix GaussianSample(const Matrix& mean, const Matrix& log_std, Rng* rng) {
  SPIRL_CHECK(SameShape(mean, log_std), "GaussianSample shapes differ");
  const Matrix eps =
      rng->NormalMatrix(static_cast<int>(mean.rows()), static_cast<int>(mean.cols()));
  return mean + (log_std.array().exp() * eps.array()).matrix();
}

Matrix TanhSquash(const Matrix& u, float scale) { return scale * u.array().tanh().matrix(); }

Matrix LogOneMinusTanhSquared(const Matrix& u) {
  const float log2 = static_cast<float>(std::log(2.0));
  return u.unaryExpr([log2](float v) { return 2.0f * (log2 - v - StableSoftplus(-2.0f * v)); });
}

RowVector TanhLogAbsDetJacobian(const Matrix& u, float scale) {
  SPIRL_CHECK(scale > 0.0f, "tanh scale must be positive");
  const float log_scale = std::log(scale);
  return (LogOneMinusTanhSquared(u).array() + log_scale).matrix().colwise().sum();
}

RowVector TanhGaussianLogProb(const Matrix& mean, const Matrix& log_std, const Matrix& u,
                              float scale) {
  return GaussianLogProb(mean, log_std, u) - TanhLogAbsDetJacobian(u, scale);
}

}  // namespace spirl::nn
