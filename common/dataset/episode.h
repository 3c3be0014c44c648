#pragma once
// Episode: one recorded trajectory of the offline dataset as plain vectors, so callers never
// touch protobuf. Steps are stored step-major: observation t is
// observations[t * obs_dim, (t + 1) * obs_dim).

#include <cstdint>
#include <span>
#include <vector>

#include "common/status.h"

namespace spirl::dataset {

// One trajectory: at step t the agent saw observation t, took action t and got reward t.
struct Episode {
  uint64_t layout_id = 0;           // environment layout the episode ran on
  uint64_t seed = 0;                // seed of the episode's environment/policy
  bool success = false;             // whether the episode reached its goal
  std::vector<float> observations;  // length() x obs_dim, step-major
  std::vector<float> actions;       // length() x action_dim, step-major
  std::vector<float> rewards;       // one per step

  // Number of steps; there is one reward per step, so this is rewards.size().
  int length() const { return static_cast<int>(rewards.size()); }

  // Observation and action of step t (0 <= t < length()).
  std::span<const float> observation(int t, int obs_dim) const {
    return std::span<const float>(observations).subspan(static_cast<size_t>(t) * obs_dim, obs_dim);
  }
  std::span<const float> action(int t, int action_dim) const {
    return std::span<const float>(actions).subspan(static_cast<size_t>(t) * action_dim, action_dim);
  }

  void Clear();
};

// Checks that the episode has at least one step, observations.size() == length() * obs_dim,
// actions.size() == length() * action_dim, and that every value is finite. Returns
// InvalidArgument naming the field and, for a non-finite value, its step and dimension.
Status ValidateEpisode(const Episode& episode, int obs_dim, int action_dim);

}  // namespace spirl::dataset
