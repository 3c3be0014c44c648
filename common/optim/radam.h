#pragma once
// RAdam with torch.optim.RAdam semantics: rho_inf = 2 / (1 - beta2) - 1 and
// rho_t = rho_inf - 2 t beta2^t / (1 - beta2^t); while rho_t <= 5 the update is the
// un-adapted lr * m_hat (bias-corrected momentum SGD), afterwards
// lr * m_hat * r_t * sqrt(1 - beta2^t) / (sqrt(v_t) + eps) with the variance rectification
// r_t = sqrt((rho_t - 4)(rho_t - 2) rho_inf / ((rho_inf - 4)(rho_inf - 2) rho_t)).
// SPiRL pretrains with RAdam, lr 1e-3, betas (0.9, 0.999).

#include "common/optim/moment_state.h"
#include "common/optim/optimizer.h"

namespace spirl::optim {

// Hyperparameters of RAdam (torch.optim.RAdam defaults).
struct RAdamOptions {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;
  // false: L2 (grad += weight_decay * param); true: AdamW-style param *= 1 - lr * weight_decay.
  bool decoupled_weight_decay = false;
};

// The RAdam optimiser over a parameter list.
class RAdam : public MomentOptimizer {
 public:
  explicit RAdam(nn::ParameterList params, const RAdamOptions& options = {});

  const RAdamOptions& options() const { return options_; }
  // rho_t after t steps, and whether step t uses the rectified (adaptive) update.
  double Rho(int64_t t) const;
  bool IsRectified(int64_t t) const { return Rho(t) > 5.0; }

 private:
  // The rectified update once rho_t > 5, else p -= lr * m / (1 - beta1^t).
  void Apply(nn::Parameter& p, const nn::Matrix& exp_avg, const nn::Matrix& exp_avg_sq,
             const MomentStep& step) override;

  RAdamOptions options_;
};

}  // namespace spirl::optim
