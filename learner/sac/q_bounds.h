#pragma once
// QBounds: the range of Q (the soft value of one transition at the learner) that a task's
// rewards allow, used to clip the critics' targets (SacAgentConfig.clip_q_target) and to warn
// when the critics leave it (a diverging run: kitchen seed 1's Q reached ~6,400 where no
// episode returns more than 4).
// Threading: plain functions and data.

#include <limits>
#include <string>

#include "env_spec/reward_bounds.h"
#include "proto/sac.pb.h"

namespace spirl::learner {

// The reward part of Q's range; infinite where unknown.
struct QBounds {
  static constexpr float kInf = std::numeric_limits<float>::infinity();
  float low = -kInf;
  float high = kInf;

  bool bounded() const { return low > -kInf || high < kInf; }
  // Does [q_min, q_max] leave [soft_low, soft_high] by more than margin()? The soft range is
  // the method's: [low - alpha kl_clamp / (1 - gamma), high] with a divergence cost, [-inf,
  // high + the largest entropy bonus] with an entropy bonus (SacAgent::SoftQLow / SoftQHigh).
  // Non-finite values are always out. (Clipped targets bound what the critics fit, not their
  // outputs: a healthy kitchen critic reached 5.8 against a bound of 4; a diverged one 6,400.)
  bool Excludes(double q_min, double q_max, double soft_low, double soft_high) const;
  // Half the bounds' width (0 when one is infinite): how far outside counts as diverging.
  double margin() const;
};

// From the per-step and per-episode bounds of a task's rewards, for transitions that hold
// `horizon` environment steps (the skill length; 1 for flat methods) and discount `gamma`:
//   high = min(most reward one episode can collect, horizon max(0, step_max) / (1 - gamma)),
//   low = max(most penalty one episode can collect, horizon min(0, step_min) / (1 - gamma)).
QBounds QBoundsFromRewards(const envs::RewardBounds& rewards, float gamma, int horizon);

// `config`'s explicit q_min / q_max where set, `derived` elsewhere.
QBounds ResolveQBounds(const proto::SacAgentConfig& config, const QBounds& derived);

// "[-1, 4]" (inf printed as such), for logs.
std::string ToString(const QBounds& bounds);

}  // namespace spirl::learner
