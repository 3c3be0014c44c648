#pragma once
// The offline block-stacking dataset: 5 randomly placed blocks per episode, the scripted
// pick-and-place policy building a random plan of towers (heights 2..4) with action noise.
// Data flow: episode index k -> worker thread (own environment, runs chunks of episodes)
// -> reorder buffer -> sink, called on the caller's thread in index order, so the output
// depends only on the options and the seed, never on thread timing.

#include <cstdint>
#include <functional>

#include "collect/block_stack/pick_place_policy.h"
#include "common/dataset/dataset_header.h"
#include "common/dataset/episode.h"
#include "common/status.h"
#include "envs/block_stack/block_stack_env.h"

namespace spirl::collect {

// What to collect; the defaults make the project's default block-stacking dataset.
struct BlockStackCollectOptions {
  int64_t num_episodes = 4000;  // ~0.9M steps (mean episode ~225 steps)
  uint64_t seed = 0;
  int num_workers = 2;
  int max_steps = 300;  // an episode ends when its plan is done, or after this many steps
  int min_tower_height = 2;
  int max_tower_height = 4;
  // placements > 0: the reference's data instead: one tower per episode, continued. A random
  // base block gets prestacked_min..prestacked_max random blocks put onto it at the start
  // (exactly centred), then the policy places `placements` more, so towers end
  // 1 + prestacked + placements tall. 0: random towers of min..max_tower_height from the table.
  int placements = 0;
  int prestacked_min = 0;
  int prestacked_max = 2;
  // Record each step's action before its noise (PickPlacePolicy::clean_action) instead of the
  // executed one: the scenes and the states visited stay those of the noisy execution (the
  // same episodes), the recorded actions are the scripted policy's intent in each of them,
  // as DART (Laskey et al. 2017) labels noise-injected demonstrations. Default false.
  bool record_clean_actions = false;
  // Continued towers only: choose the blocks by what the state shows instead of at random.
  // The base is the block nearest the gripper's start (as "tower_top" picks among equal
  // stacks), and each placement fetches the table block nearest the tower, so the data's
  // next block is a function of the observation the prior reads. The prestacked blocks stay
  // random. Default false (the reference's random choice).
  bool nearest_first = false;
  // nearest_first: blocks whose distance is within this of the nearest's tie with it, and a
  // tie goes to the block with the lowest y (a symmetric row's two neighbours: the left one).
  // Default 0 (exact ties only; those go to the lowest y too).
  double nearest_tie_margin = 0.0;
  PickPlaceOptions policy;
  envs::BlockStackEnvOptions env = DefaultEnv();  // episode_length is set from max_steps

  // 5 blocks at random places, the collection's scene.
  static envs::BlockStackEnvOptions DefaultEnv() {
    envs::BlockStackEnvOptions env;
    env.num_blocks = 5;
    env.placement = envs::BlockPlacement::kRandom;
    return env;
  }
};

// Counts of one collection run.
struct BlockStackCollectSummary {
  int64_t episodes = 0;          // passed to the sink
  int64_t steps = 0;             // steps in those episodes
  int64_t complete_plans = 0;    // episodes whose whole plan finished within max_steps
  int64_t towers_attempted = 0;  // towers whose first placement began
  int64_t towers_built = 0;      // towers standing complete after their last placement
  int64_t towers_failed = 0;     // a block slipped, fell or was misplaced
  int64_t placements = 0;        // blocks put where planned
  int64_t physics_failures = 0;  // episodes dropped because the simulation failed
  double seconds = 0.0;
  // Towers built / towers attempted (unfinished towers count as not built).
  double success_rate() const {
    return towers_attempted ? double(towers_built) / towers_attempted : 0.0;
  }
};

// One episode's record and the policy's counts.
struct BlockStackEpisodeResult {
  dataset::Episode episode;
  bool complete_plan = false;
  bool physics_failed = false;
  int towers_attempted = 0, towers_built = 0, towers_failed = 0, placements = 0;
};

using BlockStackEpisodeSink = std::function<Status(const dataset::Episode&)>;
using BlockStackCollectProgress = std::function<void(const BlockStackCollectSummary&)>;

// Checks the options (kInvalidArgument naming the field).
Status ValidateBlockStackCollectOptions(const BlockStackCollectOptions& options);

// The environment a collection's episodes run in: options.env with episode_length = max_steps.
envs::BlockStackEnvOptions BlockStackCollectEnvOptions(const BlockStackCollectOptions& options);

// Runs episode `index` of a collection on `env` (made from BlockStackCollectEnvOptions);
// deterministic in (options, index).
BlockStackEpisodeResult RunBlockStackEpisode(const BlockStackCollectOptions& options, int64_t index,
                                             envs::BlockStackEnv& env);

// The dataset header: domain "block_stack", the observation parts, a generator line with
// every setting. An episode's layout_id and seed are both its scene seed.
dataset::DatasetHeader BlockStackDatasetHeader(const BlockStackCollectOptions& options);

// Runs the collection on options.num_workers threads; episodes lost to a physics failure
// are dropped (counted) and replaced by later ones.
StatusOr<BlockStackCollectSummary> CollectBlockStackEpisodes(
    const BlockStackCollectOptions& options, const BlockStackEpisodeSink& sink,
    const BlockStackCollectProgress& progress = nullptr);

}  // namespace spirl::collect
