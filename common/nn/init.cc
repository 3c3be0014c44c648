#include "common/nn/init.h"

#include <cmath>

namespace spirl::nn {

void XavierNormal(Parameter* weight, Rng* rng, float gain) {
  const double fan_in = static_cast<double>(weight->value.cols());
  const double fan_out = static_cast<double>(weight->value.rows());
  const float stddev = gain * static_cast<float>(std::sqrt(2.0 / (fan_in + fan_out)));
  weight->value = rng->NormalMatrix(static_cast<int>(fan_out), static_cast<int>(fan_in)) * stddev;
}

void TorchLinearDefault(Parameter* weight, Parameter* bias, Rng* rng) {
  const float bound = 1.0f / std::sqrt(static_cast<float>(weight->value.cols()));
  weight->value = rng->UniformMatrix(weight->value.rows(), weight->value.cols(), -bound, bound);
  if (bias != nullptr)
    bias->value = rng->UniformMatrix(bias->value.rows(), bias->value.cols(), -bound, bound);
}

void Zeros(Parameter* p) { p->value.setZero(); }

}  // namespace spirl::nn
