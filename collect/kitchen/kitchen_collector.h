#pragma once
// The offline kitchen dataset: per episode, the scripted policy (kitchen_policy.h) completes
// a random subset of 3..4 of the four subtasks in a random order under action noise (by
// default never 3 or more in a row in the target task's order). The
// environment rewards every subtask the first time it reaches its goal (unordered).
// Data flow: episode index k -> worker thread (own environment, runs chunks of episodes)
// -> reorder buffer -> sink, called on the caller's thread in index order, so the output
// depends only on the options and the seed, never on thread timing.

#include <cstdint>
#include <functional>

#include "collect/kitchen/kitchen_policy.h"
#include "common/dataset/dataset_header.h"
#include "common/dataset/episode.h"
#include "common/status.h"
#include "envs/kitchen/kitchen_env.h"

namespace spirl::collect {

// What to collect; the defaults make the project's default kitchen dataset.
struct KitchenCollectOptions {
  int64_t num_episodes = 2000;
  uint64_t seed = 0;
  int num_workers = 2;
  int max_steps = 280;  // an episode ends when its plan is done, or after this many steps
  int min_subtasks = 3;
  int max_subtasks = 4;
  // No plan holds more than this many consecutive subtasks of the target order (microwave,
  // kettle, burner_knob, light_switch), so the target sequence and its 3-long pieces are
  // never demonstrated, as kitchen-mixed never holds its target; 0 = plans in any order.
  int max_target_run = 2;
  KitchenPolicyOptions policy;
  envs::KitchenEnvOptions env = DefaultEnv();  // episode_length is set from max_steps

  // The collection's environment: every subtask rewarded once, in any order; the episode
  // goes on after all four (the plan's retreat is recorded too).
  static envs::KitchenEnvOptions DefaultEnv() {
    envs::KitchenEnvOptions env;
    env.ordered_rewards = false;
    env.end_when_done = false;
    return env;
  }
};

// Counts of one collection run.
struct KitchenCollectSummary {
  int64_t episodes = 0;           // passed to the sink
  int64_t steps = 0;              // steps in those episodes
  int64_t complete_plans = 0;     // episodes whose whole plan finished within max_steps
  int64_t successful_plans = 0;   // episodes whose every planned subtask succeeded
  KitchenSubtaskCounts subtasks;  // attempted / succeeded per subtask
  int64_t physics_failures = 0;   // episodes dropped because the simulation failed
  double seconds = 0.0;
  // Succeeded / attempted of one subtask (0 when never attempted).
  double success_rate(envs::kitchen::Subtask s) const {
    const int i = static_cast<int>(s);
    return subtasks.attempted[i] ? double(subtasks.succeeded[i]) / subtasks.attempted[i] : 0.0;
  }
  // Over all subtasks.
  double overall_success_rate() const;
};

// One episode's record and the policy's counts.
struct KitchenEpisodeResult {
  dataset::Episode episode;
  bool complete_plan = false;
  bool physics_failed = false;
  KitchenSubtaskCounts subtasks;
};

using KitchenEpisodeSink = std::function<Status(const dataset::Episode&)>;
using KitchenCollectProgress = std::function<void(const KitchenCollectSummary&)>;

// Checks the options (kInvalidArgument naming the field).
Status ValidateKitchenCollectOptions(const KitchenCollectOptions& options);

// Runs episode `index` of a collection on `env` (made from options.env with
// episode_length = max_steps); deterministic in (options, index).
KitchenEpisodeResult RunKitchenEpisode(const KitchenCollectOptions& options, int64_t index,
                                       envs::KitchenEnv& env);

// The dataset header: domain "kitchen", the observation parts, a generator line with every
// setting. An episode's layout_id and seed are both its scene seed.
dataset::DatasetHeader KitchenDatasetHeader(const KitchenCollectOptions& options);

// Runs the collection on options.num_workers threads; episodes lost to a physics failure
// are dropped (counted) and replaced by later ones.
StatusOr<KitchenCollectSummary> CollectKitchenEpisodes(
    const KitchenCollectOptions& options, const KitchenEpisodeSink& sink,
    const KitchenCollectProgress& progress = nullptr);

}  // namespace spirl::collect
