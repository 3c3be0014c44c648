#pragma once
// Adam with torch.optim.Adam semantics (amsgrad off): optional L2 weight decay added to the
// gradient, bias-corrected moments, and eps added after the square root of the bias-corrected
// second moment. SPiRL's SAC uses Adam with lr 3e-4.

#include "common/optim/moment_state.h"
#include "common/optim/optimizer.h"

namespace spirl::optim {

// Hyperparameters of Adam (torch.optim.Adam defaults).
struct AdamOptions {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;  // L2 penalty: grad += weight_decay * param
};

// The Adam optimiser over a parameter list.
class Adam : public Optimizer {
 public:
  explicit Adam(nn::ParameterList params, const AdamOptions& options = {});

  void Step() override;
  std::vector<NamedMatrix> State() override { return state_.Named(params_); }
  Status ValidateState() const override { return state_.Validate(params_); }

  const AdamOptions& options() const { return options_; }
  // Updates applied so far to parameter i.
  int64_t step_count(size_t i) const { return state_.step(i); }

 private:
  AdamOptions options_;
  MomentState state_;
};

}  // namespace spirl::optim
