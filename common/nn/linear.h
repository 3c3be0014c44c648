#pragma once
// Linear: y = W x + b with W out x in (b optional), on features x batch inputs.

#include <string>

#include "common/nn/module.h"
#include "common/nn/ops.h"
#include "common/nn/random.h"

namespace spirl::nn {

// Fully connected layer; weights Xavier-normal and bias zero unless re-initialised.
class Linear : public Module {
 public:
  Linear(const std::string& name, int in_features, int out_features, bool bias, Rng* rng);

  Var Forward(Tape& tape, const Var& x);
  void CollectParameters(ParameterList* out) override;

  int in_features() const { return static_cast<int>(weight_.value.cols()); }
  int out_features() const { return static_cast<int>(weight_.value.rows()); }
  bool has_bias() const { return has_bias_; }
  Parameter& weight() { return weight_; }
  Parameter& bias() { return bias_; }  // only meaningful when has_bias()

 private:
  bool has_bias_;
  Parameter weight_;
  Parameter bias_;
};

}  // namespace spirl::nn
