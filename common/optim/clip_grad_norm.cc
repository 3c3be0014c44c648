#include "common/optim/clip_grad_norm.h"

#include <cmath>

namespace spirl::optim {

double GradNorm(const nn::ParameterList& params) {
  double sum_sq = 0.0;
  for (const nn::Parameter* p : params) {
    if (!p->trainable) continue;
    sum_sq += p->grad.cast<double>().squaredNorm();
  }
  return std::sqrt(sum_sq);
}

double ClipGradNorm(const nn::ParameterList& params, double max_norm) {
  const double total_norm = GradNorm(params);
  const double coefficient = max_norm / (total_norm + 1e-6);
  // `!(c >= 1)` also scales when c is NaN (torch multiplies by clamp(c, max=1) always).
  if (!(coefficient >= 1.0)) {
    const float c = static_cast<float>(coefficient);
    for (nn::Parameter* p : params) {
      if (p->trainable) p->grad *= c;
    }
  }
  return total_norm;
}

}  // namespace spirl::optim
