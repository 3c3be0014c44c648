#pragma once
// Monte-Carlo KL estimate KL(q || p) ~ mean_s [log q(u_s) - log p(u_s)], u_s ~ q drawn with
// the reparameterisation trick so gradients reach q's mean and log-std. p can be any density
// with a LogProb(Var) -> 1 x batch method (DiagGaussian, GaussianMixture, ...) or a function.
// SPiRL estimates the policy-to-prior divergence this way with 10 samples of the pre-tanh
// Gaussian, clamped to [-100, 100].

#include <concepts>
#include <functional>
#include <vector>

#include "common/nn/distributions/diag_gaussian.h"

namespace spirl::nn {

// Log-density of a batch of points (latent x batch) -> 1 x batch.
using LogProbFn = std::function<Var(const Var& x)>;

// Anything with a `Var LogProb(const Var&) const` returning 1 x batch.
template <typename P>
concept HasLogProb = requires(const P& p, const Var& x) {
  { p.LogProb(x) } -> std::convertible_to<Var>;
};

// Clamp applied to the per-column estimate (after averaging over samples), as in SPiRL.
struct KlClamp {
  bool enabled = true;
  float lo = -100.0f;
  float hi = 100.0f;
};

// Estimate from `num_samples` reparameterised draws of q: 1 x batch.
Var SampledKl(const DiagGaussian& q, const LogProbFn& p_log_prob, int num_samples, Rng* rng,
              const KlClamp& clamp = {});

// The same with given noise, one latent x batch matrix per sample (for fixed-noise checks).
Var SampledKlWithNoise(const DiagGaussian& q, const LogProbFn& p_log_prob,
                       const std::vector<Matrix>& noise, const KlClamp& clamp = {});

// Overloads for a distribution object p.
template <HasLogProb P>
Var SampledKl(const DiagGaussian& q, const P& p, int num_samples, Rng* rng,
              const KlClamp& clamp = {}) {
  return SampledKl(q, LogProbFn([&p](const Var& x) { return p.LogProb(x); }), num_samples, rng,
                   clamp);
}

template <HasLogProb P>
Var SampledKlWithNoise(const DiagGaussian& q, const P& p, const std::vector<Matrix>& noise,
                       const KlClamp& clamp = {}) {
  return SampledKlWithNoise(q, LogProbFn([&p](const Var& x) { return p.LogProb(x); }), noise,
                            clamp);
}

}  // namespace spirl::nn
