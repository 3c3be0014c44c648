#include "common/optim/adam.h"

#include <cmath>

namespace spirl::optim {

Adam::Adam(nn::ParameterList params, const AdamOptions& options)
    : Optimizer(std::move(params), options.lr), options_(options), state_(params_) {
  SPIRL_CHECK(options.lr >= 0.0 && options.eps >= 0.0 && options.weight_decay >= 0.0,
              "Adam needs lr, eps, weight_decay >= 0");
  SPIRL_CHECK(
      options.beta1 >= 0.0 && options.beta1 < 1.0 && options.beta2 >= 0.0 && options.beta2 < 1.0,
      "Adam betas must lie in [0, 1)");
}

void Adam::Step() {
  const float beta2 = static_cast<float>(options_.beta2);
  const float one_minus_beta1 = static_cast<float>(1.0 - options_.beta1);
  const float one_minus_beta2 = static_cast<float>(1.0 - options_.beta2);
  const float weight_decay = static_cast<float>(options_.weight_decay);
  const float eps = static_cast<float>(options_.eps);
  for (size_t i = 0; i < params_.size(); ++i) {
    nn::Parameter& p = *params_[i];
    if (!p.trainable) continue;
    SPIRL_CHECK(p.grad.rows() == p.value.rows() && p.grad.cols() == p.value.cols(),
                "Adam: " + p.name + " has no gradient of its shape (ZeroGrad before Backward)");
    MomentState::Slots& s = state_.slots(i);
    const int64_t t = state_.IncrementStep(i);
    auto m = s.exp_avg.array();
    auto v = s.exp_avg_sq.array();
    auto update_moments = [&](const auto& g) {
      m += one_minus_beta1 * (g - m);  // exp_avg.lerp_(grad, 1 - beta1)
      v = beta2 * v + one_minus_beta2 * g.square();
    };
    if (weight_decay != 0.0f) {
      update_moments((p.grad.array() + weight_decay * p.value.array()).eval());
    } else {
      update_moments(p.grad.array());
    }
    const double bias_correction1 = 1.0 - std::pow(options_.beta1, static_cast<double>(t));
    const double bias_correction2 = 1.0 - std::pow(options_.beta2, static_cast<double>(t));
    const float step_size = static_cast<float>(lr_ / bias_correction1);
    const float bias_correction2_sqrt = static_cast<float>(std::sqrt(bias_correction2));
    p.value.array() -= step_size * m / (v.sqrt() / bias_correction2_sqrt + eps);
  }
}

}  // namespace spirl::optim
