#pragma once
// The offline maze dataset, made the way D4RL made maze2d's: random layouts, a random start
// and goal per episode, the scripted waypoint controller driving the point mass.
// Data flow: layout index k -> worker thread (generate layout, run its episodes) ->
// reorder buffer -> sink, called on the caller's thread in layout order, so the output
// depends only on the options and the seed, never on thread timing.

#include <cstdint>
#include <functional>

#include "collect/waypoint_controller.h"
#include "common/dataset/dataset_header.h"
#include "common/dataset/episode.h"
#include "common/status.h"
#include "envs/maze_env.h"
#include "envs/maze_generator.h"

namespace spirl::collect {

// The collector's default layouts: 20 x 20, each layout corridors or rooms by its seed.
inline envs::MazeGeneratorOptions MixedLayouts() {
  envs::MazeGeneratorOptions maze;
  maze.style = envs::MazeStyle::kMixed;
  return maze;
}

// What to collect; the defaults make the project's default dataset.
struct MazeCollectOptions {
  int64_t num_episodes = 3600;  // episodes kept (after dropping short ones); ~1M steps
  envs::MazeGeneratorOptions maze = MixedLayouts();  // 20 x 20 random layouts, both styles
  int episodes_per_layout = 10;
  int max_steps = 500;  // an episode ends at the goal or after this many steps
  int min_steps = 21;   // shorter episodes (<= 20 steps) are dropped
  // Goals are drawn among cells at this shortest-path distance (in cells) from the start.
  int min_goal_distance = 6;
  int max_goal_distance = 25;   // ~14 steps per cell: reachable within max_steps
  double goal_tolerance = 0.5;  // the goal is reached within this distance of its centre
  WaypointControllerOptions controller;
  envs::MazeEnvOptions env;  // observation settings; episode length and radius come from above
  uint64_t seed = 0;
  int num_workers = 2;
};

// Counts of one collection run.
struct MazeCollectSummary {
  int64_t episodes = 0;       // kept and passed to the sink
  int64_t steps = 0;          // steps in kept episodes
  int64_t attempts = 0;       // episodes run, kept or dropped
  int64_t reached_goal = 0;   // attempts in which the controller reached its goal
  int64_t dropped_short = 0;  // attempts of <= min_steps - 1 steps
  int64_t layouts = 0;
  double seconds = 0.0;
  double planner_success_rate() const { return attempts ? double(reached_goal) / attempts : 0.0; }
};

// Receives kept episodes in order; a non-OK status stops the collection and is returned.
using EpisodeSink = std::function<Status(const dataset::Episode&)>;
// Called on the caller's thread after each layout's episodes reached the sink.
using CollectProgress = std::function<void(const MazeCollectSummary&)>;

// Checks the options (kInvalidArgument naming the field).
Status ValidateCollectOptions(const MazeCollectOptions& options);

// Runs the collection on options.num_workers threads.
StatusOr<MazeCollectSummary> CollectMazeEpisodes(const MazeCollectOptions& options,
                                                 const EpisodeSink& sink,
                                                 const CollectProgress& progress = nullptr);

}  // namespace spirl::collect
