#include "common/model/prior_distribution.h"

namespace spirl::model {

nn::Var PriorDistribution::LogProb(const nn::Var& z) const {
  return gaussian_ ? gaussian_->LogProb(z) : mixture_->LogProb(z);
}

nn::Var PriorDistribution::Sample(nn::Tape& tape, nn::Rng* rng) const {
  return gaussian_ ? gaussian_->Sample(tape, rng) : mixture_->Sample(tape, rng);
}

nn::Matrix PriorDistribution::Mode() const {
  if (gaussian_) return gaussian_->mean.value();
  const nn::Matrix& logits = mixture_->logits.value();
  nn::Matrix mode(mixture_->latent_dim(), mixture_->batch());
  for (int col = 0; col < mixture_->batch(); ++col) {
    Eigen::Index best = 0;
    logits.col(col).maxCoeff(&best);
    mode.col(col) = mixture_->components[best].mean.value().col(col);
  }
  return mode;
}

}  // namespace spirl::model
