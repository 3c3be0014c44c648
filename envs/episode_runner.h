#pragma once
// EpisodeRunner: the one skill-executor episode loop, shared by `spirl train` (training and
// evaluation), the evaluator daemon, trained-policy playback (`spirl evaluate`, the render
// commands) and prior rollouts:
//   Reset(seed) -> every H steps policy(obs) -> skill z -> SkillExecutor decodes H actions
//     -> Env::Step each -> summed return, sticky success, Env::episode_score() at the end
// Without a SkillExecutor (flat agents: the SAC baselines, random actions) the policy's
// output is the action itself and the policy acts every step. An episode ends when the env
// reports done (its goal, failure or time limit). The actor daemon's batched rollout
// (actor/service/batched_skill_rollout) is the batched form of the same loop.
// Threading: not thread-safe; one runner, with its env and executor, per thread.

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "common/model/skill_executor.h"
#include "common/nn/tensor.h"
#include "envs/env.h"

namespace spirl::envs {

// The high-level action at an observation: a skill z (latent_dim floats) when the runner
// has a SkillExecutor, else the env action (action_spec().dim floats).
using EpisodePolicy = std::function<nn::Vector(std::span<const float> obs)>;

// Sees every observation of an episode: step 0 right after Reset, then each one after a
// low-level step, with the number of steps taken so far (length + 1 calls in all). The env
// is in the state the observation describes, so an observer may read it (e.g. its qpos).
using EpisodeObserver = std::function<void(int step, std::span<const float> obs)>;

// What one episode came to.
struct EpisodeResult {
  uint64_t seed = 0;     // the Reset seed
  bool success = false;  // some step reported info.success
  double ret = 0.0;      // summed reward
  double score = 0.0;    // Env::episode_score() after the last step; 0 where it has none
  int length = 0;        // low-level steps
  int decisions = 0;     // policy calls (skills for skill agents, steps for flat ones)
};

// One mode's means over episodes: success_rate, mean_return and mean_score add x / n per
// episode in order (the trainer's and the evaluator's metrics rows).
struct EpisodeSummary {
  double success_rate = 0;
  double mean_return = 0;
  double mean_score = 0;  // the domain's episode score (Env::episode_score); 0 without one
  int episodes = 0;
};
EpisodeSummary SummarizeEpisodes(std::span<const EpisodeResult> episodes);

// One policy decision played out: its action and the low-level steps it took.
struct Decision {
  nn::Vector action;       // what the policy returned (z, or the env action for flat agents)
  double reward = 0;       // summed over the steps
  int steps = 0;           // H, or fewer when the episode ended inside the skill; 1 for flat
  bool done = false;       // the episode ended
  bool truncated = false;  // ... only because it reached its length (StepInfo.truncated)
};

// Seed of evaluation episode `episode` of round `round` in one mode: what `spirl train`
// evaluates on and the evaluator daemon replays (MixSeed(round * 1000 + episode, + 500 for
// the stochastic mode)). Distinct per (round, episode, mode) for episode < 500.
uint64_t EvaluationSeed(uint64_t round, int episode, bool stochastic);

// Plays episodes of one env with one (optional) skill executor.
class EpisodeRunner {
 public:
  // `env` and `executor` (null: a flat agent) are not owned and must outlive the runner.
  EpisodeRunner(Env* env, model::SkillExecutor* executor);

  // Starts an episode from env.Reset(seed); calls `observer` with step 0.
  void Reset(uint64_t seed, const EpisodeObserver& observer = {});
  // Asks `policy` once at obs() and executes its skill for H steps (one for a flat agent),
  // fewer when the episode ends. Must not be called once done().
  Decision Step(const EpisodePolicy& policy, const EpisodeObserver& observer = {});
  // Reset(seed), then Steps until the episode ends; returns it.
  EpisodeResult Run(uint64_t seed, const EpisodePolicy& policy,
                    const EpisodeObserver& observer = {});

  // The current observation (the last one after the episode ended).
  std::span<const float> obs() const { return obs_; }
  // The episode so far (final once done()).
  const EpisodeResult& episode() const { return episode_; }
  bool done() const { return done_; }
  // Low-level steps per decision: the skill horizon H, or 1 without an executor.
  int horizon() const { return executor_ != nullptr ? executor_->horizon() : 1; }
  Env& env() { return *env_; }

 private:
  Env* env_;
  model::SkillExecutor* executor_;
  std::vector<float> obs_;
  EpisodeResult episode_;
  bool done_ = true;
};

}  // namespace spirl::envs
