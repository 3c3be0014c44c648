#pragma once
// The environment interface shared by the actor, the data collector and the evaluator:
// reset(seed) and step(action) write float32 observations into caller-owned buffers, so a
// batch of environments can fill one contiguous N x obs_dim array without copies.

#include <cstdint>
#include <optional>
#include <span>

#include "common/obs/obs_spec.h"
#include "common/status.h"
#include "env_spec/action_spec.h"

namespace spirl::envs {

// Per-step facts beyond the reward: `success` is sticky for the episode (the goal was
// reached at some step so far); `truncated` marks the end by time limit.
struct StepInfo {
  bool success = false;
  bool at_goal = false;
  bool truncated = false;
  int step = 0;  // steps taken in this episode, counting this one
};

// What step() returns besides the observation it writes.
struct StepResult {
  float reward = 0.0f;
  bool done = false;
  StepInfo info;
};

// One episodic environment. Not thread-safe: one thread drives one environment at a time,
// but distinct environments may be stepped concurrently.
class Env {
 public:
  virtual ~Env() = default;

  virtual const ObsSpec& observation_spec() const = 0;
  virtual const ActionSpec& action_spec() const = 0;

  // Starts an episode; the same seed gives the same episode for the same action sequence.
  // `obs` must hold observation_spec().dim floats.
  virtual void Reset(uint64_t seed, std::span<float> obs) = 0;

  // Applies `action` (action_spec().dim floats) for one control step and writes the next
  // observation. Stepping after done is a programmer error.
  virtual StepResult Step(std::span<const float> action, std::span<float> obs) = 0;

  // The domain's episode score of the current (or just finished) episode, the metric
  // besides success: stacked blocks for block stacking, subtasks completed for the kitchen;
  // nullopt for environments without one (the maze).
  virtual std::optional<double> episode_score() const { return std::nullopt; }

  // Makes this environment an exact copy of `other`'s current state, so that both continue
  // identically from here under the same actions (a scene to look ahead in).
  // kFailedPrecondition where a domain cannot; kInvalidArgument when `other` is another kind or
  // configuration.
  virtual Status CopyStateFrom(const Env& other) {
    (void)other;
    return FailedPreconditionError("this environment cannot copy another's state");
  }
};

}  // namespace spirl::envs
