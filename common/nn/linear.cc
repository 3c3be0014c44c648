#include "common/nn/linear.h"

#include "common/nn/init.h"
#include "common/status.h"

namespace spirl::nn {

Linear::Linear(const std::string& name, int in_features, int out_features, bool bias, Rng* rng)
    : has_bias_(bias),
      weight_(JoinName(name, "weight"), out_features, in_features),
      bias_(JoinName(name, "bias"), bias ? out_features : 0, bias ? 1 : 0) {
  SPIRL_CHECK(in_features > 0 && out_features > 0, "Linear " + name + " needs positive sizes");
  XavierNormal(&weight_, rng);
}

Var Linear::Forward(Tape& tape, const Var& x) {
  SPIRL_CHECK(x.rows() == in_features(), weight_.name + ": input has " + std::to_string(x.rows()) +
                                             " rows, expected " + std::to_string(in_features()));
  Var w = tape.Param(&weight_);
  if (!has_bias_) return Affine(w, x);
  return Affine(w, x, tape.Param(&bias_));
}

void Linear::CollectParameters(ParameterList* out) {
  out->push_back(&weight_);
  if (has_bias_) out->push_back(&bias_);
}

}  // namespace spirl::nn
