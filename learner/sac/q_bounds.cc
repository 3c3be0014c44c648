#include "learner/sac/q_bounds.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace spirl::learner {

double QBounds::margin() const {
  const double width = static_cast<double>(high) - static_cast<double>(low);
  return std::isfinite(width) ? 0.5 * width : 0.0;
}

bool QBounds::Excludes(double q_min, double q_max, double soft_low, double soft_high) const {
  if (!std::isfinite(q_min) || !std::isfinite(q_max)) return true;
  return q_max > soft_high + margin() || q_min < soft_low - margin();
}

QBounds QBoundsFromRewards(const envs::RewardBounds& rewards, float gamma, int horizon) {
  const double steps = static_cast<double>(horizon) / (1.0 - static_cast<double>(gamma));
  QBounds b;
  b.high = static_cast<float>(
      std::min<double>(rewards.return_max, steps * std::max(0.0f, rewards.step_max)));
  b.low = static_cast<float>(
      std::max<double>(rewards.return_min, steps * std::min(0.0f, rewards.step_min)));
  return b;
}

QBounds ResolveQBounds(const proto::SacAgentConfig& config, const QBounds& derived) {
  QBounds b = derived;
  if (config.has_q_max()) b.high = config.q_max();
  if (config.has_q_min()) b.low = config.q_min();
  return b;
}

std::string ToString(const QBounds& bounds) {
  std::ostringstream out;
  out << "[" << bounds.low << ", " << bounds.high << "]";
  return out.str();
}

}  // namespace spirl::learner
