#include "common/optim/radam.h"

#include <cmath>

namespace spirl::optim {

RAdam::RAdam(nn::ParameterList params, const RAdamOptions& options)
    : MomentOptimizer(std::move(params),
                      MomentOptions{.lr = options.lr,
                                    .beta1 = options.beta1,
                                    .beta2 = options.beta2,
                                    .eps = options.eps,
                                    .weight_decay = options.weight_decay,
                                    .decoupled_weight_decay = options.decoupled_weight_decay},
                      "RAdam"),
      options_(options) {}

double RAdam::Rho(int64_t t) const {
  const double beta2 = options_.beta2;
  const double rho_inf = 2.0 / (1.0 - beta2) - 1.0;
  const double beta2_t = std::pow(beta2, static_cast<double>(t));
  return rho_inf - 2.0 * static_cast<double>(t) * beta2_t / (1.0 - beta2_t);
}

void RAdam::Apply(nn::Parameter& p, const nn::Matrix& exp_avg, const nn::Matrix& exp_avg_sq,
                  const MomentStep& step) {
  const float eps = static_cast<float>(options_.eps);
  const double rho_inf = 2.0 / (1.0 - options_.beta2) - 1.0;
  const double rho_t = Rho(step.t);
  auto m = exp_avg.array();
  auto v = exp_avg_sq.array();
  // bias-corrected first moment: m / bias_correction1
  const float inv_bias_correction1 = static_cast<float>(1.0 / step.bias_correction1);
  const float lr = static_cast<float>(lr_);
  if (rho_t > 5.0) {
    const double rect = std::sqrt((rho_t - 4.0) * (rho_t - 2.0) * rho_inf /
                                  ((rho_inf - 4.0) * (rho_inf - 2.0) * rho_t));
    const float bias_correction2_sqrt = static_cast<float>(std::sqrt(step.bias_correction2));
    const float rect_f = static_cast<float>(rect);
    p.value.array() -=
        (m * inv_bias_correction1) * lr * (bias_correction2_sqrt / (v.sqrt() + eps)) * rect_f;
  } else {
    p.value.array() -= (m * inv_bias_correction1) * lr;
  }
}

}  // namespace spirl::optim
