#include "common/optim/radam.h"

#include <cmath>

namespace spirl::optim {

RAdam::RAdam(nn::ParameterList params, const RAdamOptions& options)
    : Optimizer(std::move(params), options.lr), options_(options), state_(params_) {
  SPIRL_CHECK(options.lr >= 0.0 && options.eps >= 0.0 && options.weight_decay >= 0.0,
              "RAdam needs lr, eps, weight_decay >= 0");
  SPIRL_CHECK(
      options.beta1 >= 0.0 && options.beta1 < 1.0 && options.beta2 >= 0.0 && options.beta2 < 1.0,
      "RAdam betas must lie in [0, 1)");
}

double RAdam::Rho(int64_t t) const {
  const double beta2 = options_.beta2;
  const double rho_inf = 2.0 / (1.0 - beta2) - 1.0;
  const double beta2_t = std::pow(beta2, static_cast<double>(t));
  return rho_inf - 2.0 * static_cast<double>(t) * beta2_t / (1.0 - beta2_t);
}

void RAdam::Step() {
  const float beta2 = static_cast<float>(options_.beta2);
  const float one_minus_beta1 = static_cast<float>(1.0 - options_.beta1);
  const float one_minus_beta2 = static_cast<float>(1.0 - options_.beta2);
  const float weight_decay = static_cast<float>(options_.weight_decay);
  const float eps = static_cast<float>(options_.eps);
  const double rho_inf = 2.0 / (1.0 - options_.beta2) - 1.0;
  for (size_t i = 0; i < params_.size(); ++i) {
    nn::Parameter& p = *params_[i];
    if (!p.trainable) continue;
    SPIRL_CHECK(p.grad.rows() == p.value.rows() && p.grad.cols() == p.value.cols(),
                "RAdam: " + p.name + " has no gradient of its shape (ZeroGrad before Backward)");
    MomentState::Slots& s = state_.slots(i);
    const int64_t t = state_.IncrementStep(i);
    auto m = s.exp_avg.array();
    auto v = s.exp_avg_sq.array();
    auto update_moments = [&](const auto& g) {
      m += one_minus_beta1 * (g - m);
      v = beta2 * v + one_minus_beta2 * g.square();
    };
    if (weight_decay != 0.0f && !options_.decoupled_weight_decay) {
      update_moments((p.grad.array() + weight_decay * p.value.array()).eval());
    } else {
      if (weight_decay != 0.0f) {
        p.value *= static_cast<float>(1.0 - lr_ * options_.weight_decay);
      }
      update_moments(p.grad.array());
    }
    const double bias_correction1 = 1.0 - std::pow(options_.beta1, static_cast<double>(t));
    const double bias_correction2 = 1.0 - std::pow(options_.beta2, static_cast<double>(t));
    const double rho_t = Rho(t);
    // bias-corrected first moment: m / bias_correction1
    const float inv_bias_correction1 = static_cast<float>(1.0 / bias_correction1);
    const float lr = static_cast<float>(lr_);
    if (rho_t > 5.0) {
      const double rect = std::sqrt((rho_t - 4.0) * (rho_t - 2.0) * rho_inf /
                                    ((rho_inf - 4.0) * (rho_inf - 2.0) * rho_t));
      const float bias_correction2_sqrt = static_cast<float>(std::sqrt(bias_correction2));
      const float rect_f = static_cast<float>(rect);
      p.value.array() -=
          (m * inv_bias_correction1) * lr * (bias_correction2_sqrt / (v.sqrt() + eps)) * rect_f;
    } else {
      p.value.array() -= (m * inv_bias_correction1) * lr;
    }
  }
}

}  // namespace spirl::optim
