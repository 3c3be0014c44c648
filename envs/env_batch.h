#pragma once
// A batch of environments stepped with one call: actions (N x action_dim) in,
// observations (N x obs_dim, contiguous, row i = env i), rewards and dones out. With
// auto_reset, an environment that finishes is reset at once: its final observation goes to
// final_observation(i) and observations() already holds the next episode's first one.
// Data flow: batch actions -> env i Step (in order, calling thread) -> batch buffers.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "envs/env.h"

namespace spirl::envs {

// Owns N environments with identical specs. Not thread-safe; one thread drives it.
class EnvBatch {
 public:
  // All environments must share observation and action specs (checked); N >= 1.
  explicit EnvBatch(std::vector<std::unique_ptr<Env>> envs, bool auto_reset = true);

  int size() const { return static_cast<int>(envs_.size()); }
  const ObsSpec& observation_spec() const { return envs_.front()->observation_spec(); }
  const ActionSpec& action_spec() const { return envs_.front()->action_spec(); }
  Env& env(int i) { return *envs_[i]; }

  // Resets every environment; env i gets seed DeriveSeed(seed, i), and later automatic
  // resets draw the next seeds of the same per-env stream, so runs are reproducible.
  void ResetAll(uint64_t seed);

  // Steps every environment with its row of `actions`; results()[i].done marks env i's
  // episode ending at this step. Without auto_reset, stepping a done env is a programmer
  // error (call Reset(i, seed) first).
  void Step(std::span<const float> actions);

  // Resets env i alone with an explicit seed.
  void Reset(int i, uint64_t seed);

  std::span<const float> observations() const { return observations_; }
  // The last observation of env i's episode that ended at the latest Step (auto_reset).
  std::span<const float> final_observation(int i) const;
  std::span<const float> observation(int i) const;
  std::span<const float> rewards() const { return rewards_; }
  std::span<const StepResult> results() const { return results_; }
  // Episodes that finished so far (all envs) and how many of them were successes.
  int64_t finished_episodes() const { return finished_; }
  int64_t successful_episodes() const { return successes_; }

 private:
  void ResetOne(int i);
  std::span<float> Row(std::vector<float>& buffer, int i);

  std::vector<std::unique_ptr<Env>> envs_;
  bool auto_reset_;
  int obs_dim_;
  int action_dim_;
  std::vector<float> observations_;
  std::vector<float> final_observations_;
  std::vector<float> rewards_;
  std::vector<StepResult> results_;
  std::vector<uint64_t> env_seed_;
  std::vector<uint64_t> episode_index_;
  int64_t finished_ = 0;
  int64_t successes_ = 0;
};

}  // namespace spirl::envs
