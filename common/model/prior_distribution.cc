#include "common/model/prior_distribution.h"

#include <vector>

#include "common/status.h"

namespace spirl::model {

nn::Var PriorDistribution::LogProb(const nn::Var& z) const {
  return gaussian_ ? gaussian_->LogProb(z) : mixture_->LogProb(z);
}

nn::Var PriorDistribution::Sample(nn::Tape& tape, nn::Rng* rng) const {
  return gaussian_ ? gaussian_->Sample(tape, rng) : mixture_->Sample(tape, rng);
}

nn::Matrix PriorDistribution::SampleAtTemperature(nn::Tape& tape, nn::Rng* rng,
                                                  float temperature) const {
  SPIRL_CHECK(temperature >= 0.0f, "SampleAtTemperature: the temperature must be >= 0");
  if (temperature == 1.0f) return Sample(tape, rng).value();  // Sample's bits exactly
  if (gaussian_) {
    const nn::Matrix& mean = gaussian_->mean.value();
    return mean + temperature * (gaussian_->Sample(tape, rng).value() - mean);
  }
  std::vector<int> chosen;
  const nn::Matrix z = mixture_->Sample(tape, rng, &chosen).value();
  nn::Matrix mean(z.rows(), z.cols());
  for (Eigen::Index col = 0; col < z.cols(); ++col)
    mean.col(col) = mixture_->components[chosen[static_cast<size_t>(col)]].mean.value().col(col);
  return mean + temperature * (z - mean);
}

PriorDistribution::Component PriorDistribution::ModeComponent() const {
  if (gaussian_) return {gaussian_->mean.value(), gaussian_->log_std.value()};
  const nn::Matrix& logits = mixture_->logits.value();
  Component mode{nn::Matrix(mixture_->latent_dim(), mixture_->batch()),
                 nn::Matrix(mixture_->latent_dim(), mixture_->batch())};
  for (int col = 0; col < mixture_->batch(); ++col) {
    Eigen::Index best = 0;
    logits.col(col).maxCoeff(&best);
    mode.mean.col(col) = mixture_->components[best].mean.value().col(col);
    mode.log_std.col(col) = mixture_->components[best].log_std.value().col(col);
  }
  return mode;
}

}  // namespace spirl::model
