#pragma once
// Polyak averaging of target networks: target = (1 - tau) * target + tau * online, applied to
// every listed parameter whether or not it is trainable (targets are usually frozen). SAC uses
// tau = 5e-3 after every update.

#include "common/nn/parameter.h"

namespace spirl::optim {

// Blends `online` into `target` in place; the lists must match in length and shapes.
void PolyakUpdate(const nn::ParameterList& target, const nn::ParameterList& online, double tau);

}  // namespace spirl::optim
