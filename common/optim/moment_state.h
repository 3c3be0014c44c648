#pragma once
// MomentState: the per-parameter state of Adam-family optimisers, as in torch.optim: a step
// count, the first moment (exp_avg) and the second moment (exp_avg_sq), each parameter-shaped.
// Step counts are stored as 1 x 2 float matrices (high and low 24-bit halves, so every count
// below 2^48 is exact) so that all state is a list of named matrices.

#include <cstdint>
#include <vector>

#include "common/nn/parameter.h"
#include "common/optim/optimizer.h"
#include "common/status.h"

namespace spirl::optim {

// Encodes a non-negative step count as a 1 x 2 matrix {count >> 24, count & (2^24 - 1)}.
void EncodeStep(int64_t step, nn::Matrix* out);
// Decodes EncodeStep's matrix; -1 if it is not a valid encoding.
int64_t DecodeStep(const nn::Matrix& encoded);

// Moments and step counts for a list of parameters, created zero (as torch's lazy init).
class MomentState {
 public:
  // The state of one parameter.
  struct Slots {
    nn::Matrix step;        // 1 x 2, see EncodeStep
    nn::Matrix exp_avg;     // parameter-shaped
    nn::Matrix exp_avg_sq;  // parameter-shaped
  };

  explicit MomentState(const nn::ParameterList& params);

  Slots& slots(size_t i) { return slots_[i]; }
  const Slots& slots(size_t i) const { return slots_[i]; }
  int64_t step(size_t i) const { return DecodeStep(slots_[i].step); }
  // Increments parameter i's step count and returns the new value.
  int64_t IncrementStep(size_t i);

  // Names "<param>/step", "<param>/exp_avg", "<param>/exp_avg_sq" per parameter, in order
  // (a parameter without a name is called "param<i>").
  std::vector<NamedMatrix> Named(const nn::ParameterList& params);
  Status Validate(const nn::ParameterList& params) const;

 private:
  std::vector<Slots> slots_;
};

}  // namespace spirl::optim
