#include "common/nn/distributions/gaussian_mixture.h"

#include <cmath>

#include "common/status.h"

namespace spirl::nn {

GaussianMixture GaussianMixture::FromNetworkOutput(const Var& out, int num_components, int latent,
                                                   const LogStdBounds& bounds) {
  SPIRL_CHECK(num_components > 0 && latent > 0, "GaussianMixture needs K > 0 and latent > 0");
  SPIRL_CHECK(out.rows() == OutputRows(num_components, latent),
              "GaussianMixture output has " + std::to_string(out.rows()) + " rows, expected " +
                  std::to_string(OutputRows(num_components, latent)));
  GaussianMixture mixture;
  for (int k = 0; k < num_components; ++k) {
    mixture.components.push_back(
        DiagGaussian::FromMeanLogStd(SliceRows(out, 2 * k * latent, 2 * latent), bounds));
  }
  mixture.logits = SliceRows(out, 2 * num_components * latent, num_components);
  return mixture;
}

Var GaussianMixture::LogWeights() const { return logits - LogSumExpFeatures(logits); }

Var GaussianMixture::LogProb(const Var& x) const {
  SPIRL_CHECK(!components.empty(), "GaussianMixture without components");
  SPIRL_CHECK(logits.rows() == num_components() && logits.cols() == x.cols(),
              "GaussianMixture logits must be K x batch");
  std::vector<Var> per_component;
  per_component.reserve(components.size());
  for (const DiagGaussian& c : components) per_component.push_back(c.LogProb(x));
  return LogSumExpFeatures(ConcatRows(per_component) + LogWeights());
}

Var GaussianMixture::Sample(Tape& tape, Rng* rng, std::vector<int>* chosen) const {
  SPIRL_CHECK(&tape == logits.tape(), "GaussianMixture::Sample on a different tape");
  const Matrix& l = logits.value();
  std::vector<int> choice(static_cast<size_t>(batch()));
  for (int b = 0; b < batch(); ++b) {
    const double max = l.col(b).maxCoeff();
    double total = 0.0;
    for (int k = 0; k < num_components(); ++k)
      total += std::exp(static_cast<double>(l(k, b)) - max);
    double u = rng->Uniform01() * total;
    int k = 0;
    for (; k < num_components() - 1; ++k) {
      u -= std::exp(static_cast<double>(l(k, b)) - max);
      if (u < 0.0) break;
    }
    choice[static_cast<size_t>(b)] = k;
  }
  const Matrix eps = rng->NormalMatrix(latent_dim(), batch());
  if (chosen != nullptr) *chosen = choice;
  return SampleWith(choice, eps);
}

Var GaussianMixture::SampleWith(const std::vector<int>& choice, const Matrix& eps) const {
  SPIRL_CHECK(static_cast<int>(choice.size()) == batch(), "one component choice per column");
  Tape& tape = *logits.tape();
  Var sample;
  for (int k = 0; k < num_components(); ++k) {
    Matrix mask = Matrix::Zero(1, batch());
    bool used = false;
    for (int b = 0; b < batch(); ++b) {
      SPIRL_CHECK(choice[b] >= 0 && choice[b] < num_components(), "component index out of range");
      if (choice[b] == k) {
        mask(0, b) = 1.0f;
        used = true;
      }
    }
    if (!used) continue;
    const Var part = components[k].SampleWithNoise(eps) * tape.Constant(std::move(mask));
    sample = sample.valid() ? sample + part : part;
  }
  return sample;
}

GaussianMixture GaussianMixture::Detached() const {
  GaussianMixture detached;
  for (const DiagGaussian& c : components) detached.components.push_back(c.Detached());
  detached.logits = StopGradient(logits);
  return detached;
}

}  // namespace spirl::nn
