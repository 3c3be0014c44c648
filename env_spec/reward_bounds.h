#pragma once
// What a task's rewards can be, computed from its config (no simulator): the learner derives
// from it the range of Q that the critics may take (learner/sac/q_bounds.h).

#include <limits>

namespace spirl::envs {

// Bounds on one task's rewards; infinite where a bound is not known.
struct RewardBounds {
  static constexpr float kInf = std::numeric_limits<float>::infinity();
  float step_min = -kInf;  // one environment step
  float step_max = kInf;
  float return_min = -kInf;  // one episode's undiscounted sum
  float return_max = kInf;
};

}  // namespace spirl::envs
