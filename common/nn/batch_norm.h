#pragma once
// BatchNorm1d with PyTorch semantics over features x batch inputs: training mode normalises
// with the batch's (biased) statistics and updates running mean/variance (unbiased) with
// `momentum`; eval mode (and frozen copies) normalise with the running statistics.

#include <string>

#include "common/nn/module.h"
#include "common/nn/ops.h"

namespace spirl::nn {

// Per-feature normalisation with learned scale (gamma) and shift (beta).
class BatchNorm1d : public Module {
 public:
  BatchNorm1d(const std::string& name, int features, float eps = 1e-5f, float momentum = 0.1f);

  // training = true: batch statistics (needs >= 2 samples) and a running-statistics update.
  Var Forward(Tape& tape, const Var& x, bool training);
  void CollectParameters(ParameterList* out) override;
  void CollectBuffers(ParameterList* out) override;

  int features() const { return static_cast<int>(gamma_.value.rows()); }
  const Matrix& running_mean() const { return running_mean_.value; }
  const Matrix& running_var() const { return running_var_.value; }

 private:
  float eps_;
  float momentum_;
  Parameter gamma_;
  Parameter beta_;
  Parameter running_mean_;  // buffers, trainable = false
  Parameter running_var_;
};

}  // namespace spirl::nn
