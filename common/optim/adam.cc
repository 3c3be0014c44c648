#include "common/optim/adam.h"

#include <cmath>

namespace spirl::optim {

Adam::Adam(nn::ParameterList params, const AdamOptions& options)
    : MomentOptimizer(std::move(params),
                      MomentOptions{.lr = options.lr,
                                    .beta1 = options.beta1,
                                    .beta2 = options.beta2,
                                    .eps = options.eps,
                                    .weight_decay = options.weight_decay},
                      "Adam"),
      options_(options) {}

void Adam::Apply(nn::Parameter& p, const nn::Matrix& exp_avg, const nn::Matrix& exp_avg_sq,
                 const MomentStep& step) {
  const float eps = static_cast<float>(options_.eps);
  const float step_size = static_cast<float>(lr_ / step.bias_correction1);
  const float bias_correction2_sqrt = static_cast<float>(std::sqrt(step.bias_correction2));
  p.value.array() -=
      step_size * exp_avg.array() / (exp_avg_sq.array().sqrt() / bias_correction2_sqrt + eps);
}

}  // namespace spirl::optim
