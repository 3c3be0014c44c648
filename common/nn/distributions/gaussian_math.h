#pragma once
// Plain (non-tape) Eigen formulas for diagonal Gaussians and tanh-squashed Gaussians on
// latent x batch matrices (each column one distribution). The tape distributions use them for
// their forward values; actors use them directly where no gradient is needed.

#include "common/nn/random.h"
#include "common/nn/tensor.h"

namespace spirl::nn {

inline constexpr double kLog2Pi = 1.8378770664093454836;  // log(2 pi)

// Bounds applied to predicted log standard deviations (SPiRL clamps every log-std to [-10, 2]).
struct LogStdBounds {
  float lo = -10.0f;
  float hi = 2.0f;
};

// log_std clamped elementwise to [bounds.lo, bounds.hi].
Matrix ClampLogStd(const Matrix& log_std, const LogStdBounds& bounds);

// log N(x; mean, diag(exp(log_std))^2), summed over latent dims: 1 x batch.
RowVector GaussianLogProb(const Matrix& mean, const Matrix& log_std, const Matrix& x);

// Differential entropy, summed over latent dims: 1 x batch.
RowVector GaussianEntropy(const Matrix& log_std);

// Analytic KL(q || p) of diagonal Gaussians, summed over latent dims: 1 x batch.
RowVector GaussianKl(const Matrix& mean_q, const Matrix& log_std_q, const Matrix& mean_p,
                     const Matrix& log_std_p);

// mean + exp(log_std) * eps with eps ~ N(0, I) drawn from rng.
Matrix GaussianSample(const Matrix& mean, const Matrix& log_std, Rng* rng);

// scale * tanh(u), elementwise.
Matrix TanhSquash(const Matrix& u, float scale);

// log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)), elementwise; finite for any finite u.
Matrix LogOneMinusTanhSquared(const Matrix& u);

// log |dz/du| of z = scale * tanh(u), summed over latent dims: 1 x batch.
RowVector TanhLogAbsDetJacobian(const Matrix& u, float scale);

// Log density of z = scale * tanh(u) where u ~ N(mean, exp(log_std)^2), given u: 1 x batch.
RowVector TanhGaussianLogProb(const Matrix& mean, const Matrix& log_std, const Matrix& u,
                              float scale);

}  // namespace spirl::nn
