#pragma once
// Mlp: a stack of Linear layers with an activation (and optional BatchNorm) between them,
// built from an MlpSpec. Covers the SPiRL prior (first layer plain, the rest Linear without
// bias + BatchNorm + LeakyReLU(0.2)) and plain critic/decoder MLPs.

#include <memory>
#include <string>
#include <vector>

#include "common/nn/batch_norm.h"
#include "common/nn/linear.h"

namespace spirl::nn {

enum class Activation { kRelu, kLeakyRelu, kTanh, kNone };

struct MlpSpec {
  int input = 0;
  std::vector<int> hidden;  // widths of the hidden layers
  int output = 0;
  Activation activation = Activation::kLeakyRelu;
  float leaky_slope = 0.2f;
  // Hidden layers with index >= this get Linear(no bias) + BatchNorm; -1 disables BatchNorm.
  int batch_norm_from = -1;
};

// Applies the activation of `spec` elementwise.
Var Activate(const Var& x, Activation activation, float leaky_slope);

// Multi-layer perceptron; `training` selects BatchNorm's mode.
class Mlp : public Module {
 public:
  Mlp(const std::string& name, const MlpSpec& spec, Rng* rng);

  Var Forward(Tape& tape, const Var& x, bool training);
  void CollectParameters(ParameterList* out) override;
  void CollectBuffers(ParameterList* out) override;

  const MlpSpec& spec() const { return spec_; }
  Linear& layer(int i) { return *layers_[i]; }
  int num_layers() const { return static_cast<int>(layers_.size()); }

 private:
  MlpSpec spec_;
  std::vector<std::unique_ptr<Linear>> layers_;
  std::vector<std::unique_ptr<BatchNorm1d>> norms_;  // per hidden layer, null when none
};

}  // namespace spirl::nn
