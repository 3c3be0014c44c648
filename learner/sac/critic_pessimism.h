#pragma once
// The value a policy maximises from SAC's critics: their mean minus k times their standard
// deviation, the agent.policy_critic_pessimism k; for two critics mean(Q0, Q1) - k |Q0 - Q1| / 2.
// For two, k = 1 is min(Q0, Q1) (SAC's); larger k also penalises actions on which the critics
// disagree, as they do off the data they were fitted on (Moskovitz et al. 2021, "Tactical
// Optimism and Pessimism"); k = 0 is their mean (REDQ's policy objective for an ensemble).
// Threading: plain functions and data.

#include <span>
#include <vector>

#include "common/nn/tensor.h"

namespace spirl::learner {

// The combined value (1 x B) and its derivative in each critic's Q (weights[i], 1 x B).
struct PessimisticQ {
  nn::Matrix value;
  std::vector<nn::Matrix> weights;
};

// Two critics: the smaller has weight (1 + k) / 2, the larger (1 - k) / 2 (ties go to Q0 as
// the smaller). At k = 1 the value is min(Q0, Q1) bit for bit and the weights are 1 and 0.
PessimisticQ CombineCritics(const nn::Matrix& q0, const nn::Matrix& q1, float pessimism);

// N >= 2 critics of one shape: mean - k sd with sd the population standard deviation over
// the critics (|Q0 - Q1| / 2 for two, where this is the pair's function above). For N > 2,
// weight i = 1/N - k (Q_i - mean) / (N sd), and 1/N where the critics agree (sd = 0).
PessimisticQ CombineCritics(std::span<const nn::Matrix> q, float pessimism);

}  // namespace spirl::learner
