#pragma once
// GaussianMixture: a batch of K-component mixtures of diagonal Gaussians with per-column
// mixture logits (the GMM skill-prior option). LogProb is a stable log-sum-exp over components;
// sampling picks a component by its weight (not reparameterised) and then samples it with the
// reparameterisation trick, so gradients reach the chosen component's mean and log-std.

#include <vector>

#include "common/nn/distributions/diag_gaussian.h"

namespace spirl::nn {

// p(x) = sum_k softmax(logits)_k N(x; components[k]), per column.
struct GaussianMixture {
  std::vector<DiagGaussian> components;  // K, each latent x batch
  Var logits;                            // K x batch, unnormalised

  // Splits a (K * (2 * latent) + K) x batch network output: component k takes rows
  // [2 k latent, 2 (k + 1) latent) as (mean; log-std) (log-std clamped to `bounds`), and the
  // last K rows are the mixture logits.
  static GaussianMixture FromNetworkOutput(const Var& out, int num_components, int latent,
                                           const LogStdBounds& bounds = {});
  // Rows a network must output for this layout.
  static int OutputRows(int num_components, int latent) {
    return num_components * (2 * latent + 1);
  }

  int num_components() const { return static_cast<int>(components.size()); }
  int latent_dim() const { return components.front().latent_dim(); }
  int batch() const { return components.front().batch(); }

  // log softmax(logits): K x batch.
  Var LogWeights() const;
  // log sum_k w_k N(x; component k): 1 x batch. x is latent x batch.
  Var LogProb(const Var& x) const;
  // One sample per column; the chosen component per column goes to `chosen` when not null.
  Var Sample(Tape& tape, Rng* rng, std::vector<int>* chosen = nullptr) const;
  // The same with given component choices (one per column) and noise (latent x batch).
  Var SampleWith(const std::vector<int>& choice, const Matrix& eps) const;
  // Same values with gradients stopped (a frozen prior's output).
  GaussianMixture Detached() const;
};

}  // namespace spirl::nn
