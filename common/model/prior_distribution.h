#pragma once
// PriorDistribution: the output of a skill prior (or policy) network, either a diagonal
// Gaussian or a Gaussian mixture, behind one LogProb/Sample interface so the pretraining
// loss and SAC's sampled KL do not care which prior type the config chose.

#include <optional>

#include "common/nn/distributions/diag_gaussian.h"
#include "common/nn/distributions/gaussian_mixture.h"

namespace spirl::model {

// A batch of distributions over z (one per column).
class PriorDistribution {
 public:
  explicit PriorDistribution(nn::DiagGaussian gaussian) : gaussian_(gaussian) {}
  explicit PriorDistribution(nn::GaussianMixture mixture) : mixture_(std::move(mixture)) {}

  bool is_gaussian() const { return gaussian_.has_value(); }
  const nn::DiagGaussian& gaussian() const { return *gaussian_; }   // only when is_gaussian()
  const nn::GaussianMixture& mixture() const { return *mixture_; }  // only when !is_gaussian()

  // log p(z) summed over latent dims: 1 x batch.
  nn::Var LogProb(const nn::Var& z) const;
  // One sample per column (reparameterised for the Gaussian).
  nn::Var Sample(nn::Tape& tape, nn::Rng* rng) const;
  // A sample with its spread about its component's mean scaled by `temperature` (>= 0):
  // m + temperature * (z - m), z drawn as Sample draws it (the same stream) and m the mean of
  // the Gaussian or of the mixture component z was drawn from. 1: Sample's value, bit for bit; 0:
  // that mean (for a mixture still a random component's, not the Mode()). No gradient.
  nn::Matrix SampleAtTemperature(nn::Tape& tape, nn::Rng* rng, float temperature) const;
  // The most likely single point per column: the mean (Gaussian) or the heaviest
  // component's mean (mixture).
  nn::Matrix Mode() const { return ModeComponent().mean; }
  // The Gaussian that Mode() is the mean of, per column: the prior itself, or the heaviest
  // component of the mixture (latent x batch each).
  struct Component {
    nn::Matrix mean, log_std;
  };
  Component ModeComponent() const;

 private:
  std::optional<nn::DiagGaussian> gaussian_;
  std::optional<nn::GaussianMixture> mixture_;
};

}  // namespace spirl::model
