#pragma once
// The value a policy maximises from SAC's two critics: mean(Q0, Q1) - k |Q0 - Q1| / 2, the
// agent.policy_critic_pessimism k. k = 1 is min(Q0, Q1) (SAC's); larger k also penalises
// actions on which the critics disagree, as they do off the data they were fitted on
// (Moskovitz et al. 2021, "Tactical Optimism and Pessimism"); k = 0 is their mean.
// Threading: plain functions and data.

#include "common/nn/tensor.h"

namespace spirl::learner {

// The combined value (1 x B) and its derivatives in each critic's Q (1 x B each): the
// smaller critic has weight (1 + k) / 2, the larger (1 - k) / 2 (ties go to Q0 as the
// smaller). At k = 1 the value is min(Q0, Q1) bit for bit and the weights are 1 and 0.
struct PessimisticQ {
  nn::Matrix value, weight0, weight1;
};
PessimisticQ CombineCritics(const nn::Matrix& q0, const nn::Matrix& q1, float pessimism);

}  // namespace spirl::learner
