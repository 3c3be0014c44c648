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
class Adam : public MomentOptimizer {
 public:
  explicit Adam(nn::ParameterList params, const AdamOptions& options = {});

  const AdamOptions& options() const { return options_; }

 private:
  // p -= lr / (1 - beta1^t) * m / (sqrt(v) / sqrt(1 - beta2^t) + eps).
  void Apply(nn::Parameter& p, const nn::Matrix& exp_avg, const nn::Matrix& exp_avg_sq,
             const MomentStep& step) override;

  AdamOptions options_;
};

}  // namespace spirl::optim
