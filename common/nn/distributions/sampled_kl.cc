#include "common/nn/distributions/sampled_kl.h"

#include "common/status.h"

namespace spirl::nn {

Var SampledKl(const DiagGaussian& q, const LogProbFn& p_log_prob, int num_samples, Rng* rng,
              const KlClamp& clamp) {
  SPIRL_CHECK(num_samples > 0, "SampledKl needs at least one sample");
  std::vector<Matrix> noise;
  noise.reserve(num_samples);
  for (int s = 0; s < num_samples; ++s)
    noise.push_back(rng->NormalMatrix(q.latent_dim(), q.batch()));
  return SampledKlWithNoise(q, p_log_prob, noise, clamp);
}

Var SampledKlWithNoise(const DiagGaussian& q, const LogProbFn& p_log_prob,
                       const std::vector<Matrix>& noise, const KlClamp& clamp) {
  SPIRL_CHECK(!noise.empty(), "SampledKlWithNoise needs at least one noise matrix");
  const Var std = q.Std();  // shared by all samples
  Var total;
  for (const Matrix& eps : noise) {
    SPIRL_CHECK(eps.rows() == q.latent_dim() && eps.cols() == q.batch(), "noise shape differs");
    const Var u = q.mean + std * q.tape()->Constant(eps);  // q.SampleWithNoise(eps)
    const Var log_p = p_log_prob(u);
    SPIRL_CHECK(log_p.rows() == 1 && log_p.cols() == q.batch(), "p's LogProb must be 1 x batch");
    const Var term = q.LogProb(u) - log_p;
    total = total.valid() ? total + term : term;
  }
  Var estimate = Scale(total, 1.0f / static_cast<float>(noise.size()));
  if (clamp.enabled) estimate = Clamp(estimate, clamp.lo, clamp.hi);
  return estimate;
}

}  // namespace spirl::nn
