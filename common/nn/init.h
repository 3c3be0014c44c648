#pragma once
// Weight initialisers with PyTorch's definitions (fan_in = cols, fan_out = rows of a
// out x in weight).

#include "common/nn/parameter.h"
#include "common/nn/random.h"

namespace spirl::nn {

// N(0, gain^2 * 2 / (fan_in + fan_out)), as torch.nn.init.xavier_normal_.
void XavierNormal(Parameter* weight, Rng* rng, float gain = 1.0f);
// U(-1/sqrt(fan_in), 1/sqrt(fan_in)): torch.nn.Linear's default for weights and biases.
void TorchLinearDefault(Parameter* weight, Parameter* bias, Rng* rng);
void Zeros(Parameter* p);

}  // namespace spirl::nn
