#pragma once
// DiagGaussian: a batch of diagonal Gaussians on the tape (mean and log-std latent x batch, one
// distribution per column) with reparameterised sampling, log-density, entropy and analytic KL,
// all differentiable through the Tape. Densities are summed over latent dims: 1 x batch.

#include "common/nn/distributions/gaussian_math.h"
#include "common/nn/ops.h"
#include "common/nn/random.h"

namespace spirl::nn {

// N(mean, diag(exp(log_std))^2) per column; mean and log_std are latent x batch Vars.
struct DiagGaussian {
  Var mean;
  Var log_std;

  // Splits a (2 * latent) x batch network output: the top half is the mean, the bottom half
  // the log-std, which is clamped to `bounds` (zero gradient where clamped, as torch.clamp).
  static DiagGaussian FromMeanLogStd(const Var& stacked, const LogStdBounds& bounds = {});
  // From separate mean and raw log-std Vars; clamps the log-std to `bounds`.
  static DiagGaussian FromParts(const Var& mean, const Var& raw_log_std,
                                const LogStdBounds& bounds = {});
  // N(0, I) of the given shape, built from constants on `tape`.
  static DiagGaussian StandardNormal(Tape& tape, int latent, int batch);

  int latent_dim() const { return mean.rows(); }
  int batch() const { return mean.cols(); }
  Tape* tape() const { return mean.tape(); }

  Var Std() const;  // exp(log_std)
  // Reparameterised sample mean + std * eps, eps ~ N(0, I) drawn from rng (eps is a constant).
  Var Sample(Tape& tape, Rng* rng) const;
  // The same with given noise (latent x batch), e.g. for fixed-noise gradient checks.
  Var SampleWithNoise(const Matrix& eps) const;
  // log N(x; mean, std^2) summed over latent dims: 1 x batch. x is latent x batch.
  Var LogProb(const Var& x) const;
  // Differential entropy summed over latent dims: 1 x batch.
  Var Entropy() const;
  // Same values with gradients stopped (e.g. a frozen prior's output or a detached posterior).
  DiagGaussian Detached() const;
};

// Analytic KL(q || p) summed over latent dims: 1 x batch, differentiable w.r.t. both sides.
Var KlDivergence(const DiagGaussian& q, const DiagGaussian& p);

// Analytic KL(q || N(0, I)) summed over latent dims: 1 x batch.
Var KlToStandardNormal(const DiagGaussian& q);

}  // namespace spirl::nn
