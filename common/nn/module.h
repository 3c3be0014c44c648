#pragma once
// Module: a network part that owns Parameters. Trainable parameters and buffers (state
// that is saved but not trained, such as BatchNorm running statistics) are listed in a
// fixed registration order, which checkpoints and optimisers rely on.

#include <string>

#include "common/nn/parameter.h"

namespace spirl::nn {

// Base of every layer and network; owns its parameters, non-copyable by default is not
// required (copies are deep, which is how target networks are made).
class Module {
 public:
  virtual ~Module() = default;

  // Appends trainable parameters in registration order.
  virtual void CollectParameters(ParameterList* out) = 0;
  // Appends buffers (non-trainable saved state); none by default.
  virtual void CollectBuffers(ParameterList* out) {}

  ParameterList Parameters() {
    ParameterList list;
    CollectParameters(&list);
    return list;
  }
  ParameterList Buffers() {
    ParameterList list;
    CollectBuffers(&list);
    return list;
  }
  // Parameters followed by buffers: everything a checkpoint or snapshot must carry.
  ParameterList State() {
    ParameterList list = Parameters();
    CollectBuffers(&list);
    return list;
  }
  // Marks every parameter frozen (trainable = false) or trainable.
  void SetTrainable(bool trainable) {
    for (Parameter* p : Parameters()) p->trainable = trainable;
  }
};

// Joins name parts with '/': JoinName("prior", "linear0") == "prior/linear0".
inline std::string JoinName(const std::string& prefix, const std::string& name) {
  return prefix.empty() ? name : prefix + "/" + name;
}

}  // namespace spirl::nn
