#include "common/nn/mlp.h"

#include "common/status.h"

namespace spirl::nn {

Var Activate(const Var& x, Activation activation, float leaky_slope) {
  switch (activation) {
    case Activation::kRelu:
      return Relu(x);
    case Activation::kLeakyRelu:
      return LeakyRelu(x, leaky_slope);
    case Activation::kTanh:
      return Tanh(x);
    case Activation::kNone:
      return x;
  }
  return x;
}

Mlp::Mlp(const std::string& name, const MlpSpec& spec, Rng* rng) : spec_(spec) {
  SPIRL_CHECK(spec.input > 0 && spec.output > 0,
              "Mlp " + name + " needs positive input/output sizes");
  int in = spec.input;
  for (size_t i = 0; i < spec.hidden.size(); ++i) {
    const bool bn = spec.batch_norm_from >= 0 && static_cast<int>(i) >= spec.batch_norm_from;
    const std::string layer_name = JoinName(name, "linear" + std::to_string(i));
    layers_.push_back(std::make_unique<Linear>(layer_name, in, spec.hidden[i], /*bias=*/!bn, rng));
    norms_.push_back(bn ? std::make_unique<BatchNorm1d>(JoinName(name, "norm" + std::to_string(i)),
                                                        spec.hidden[i])
                        : nullptr);
    in = spec.hidden[i];
  }
  layers_.push_back(
      std::make_unique<Linear>(JoinName(name, "linear" + std::to_string(spec.hidden.size())), in,
                               spec.output, /*bias=*/true, rng));
}

Var Mlp::Forward(Tape& tape, const Var& x, bool training) {
  Var h = x;
  for (size_t i = 0; i + 1 < layers_.size(); ++i) {
    h = layers_[i]->Forward(tape, h);
    if (norms_[i]) h = norms_[i]->Forward(tape, h, training);
    h = Activate(h, spec_.activation, spec_.leaky_slope);
  }
  return layers_.back()->Forward(tape, h);
}

void Mlp::CollectParameters(ParameterList* out) {
  for (size_t i = 0; i < layers_.size(); ++i) {
    layers_[i]->CollectParameters(out);
    if (i < norms_.size() && norms_[i]) norms_[i]->CollectParameters(out);
  }
}

void Mlp::CollectBuffers(ParameterList* out) {
  for (auto& norm : norms_) {
    if (norm) norm->CollectBuffers(out);
  }
}

}  // namespace spirl::nn
