#pragma once
// Gradient-norm clipping with torch.nn.utils.clip_grad_norm_ semantics (L2 norm over all
// gradients jointly; error_if_nonfinite = false). Frozen parameters (trainable == false) are
// ignored, as torch ignores parameters without a gradient.

#include "common/nn/parameter.h"

namespace spirl::optim {

// Joint L2 norm of the trainable parameters' gradients.
double GradNorm(const nn::ParameterList& params);

// Multiplies every trainable gradient by min(1, max_norm / (total_norm + 1e-6)) and returns the
// total norm before clipping. A non-finite norm makes the gradients non-finite, as in torch.
double ClipGradNorm(const nn::ParameterList& params, double max_norm);

}  // namespace spirl::optim
