#include "common/model/prior_distribution.h"

namespace spirl::model {

nn::Var PriorDistribution::LogProb(const nn::Var& z) const {
  return gaussian_ ? gaussian_->LogProb(z) : mixture_->LogProb(z);
}

nn::Var PriorDistribution::Sample(nn::Tape& tape, nn::Rng* rng) const {
  return gaussian_ ? gaussian_->Sample(tape, rng) : mixture_->Sample(tape, rng);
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
