#include "actor/collect/layout_episodes.h"

#include <cmath>

#include "actor/collect/maze_dataset_meta.h"
#include "actor/envs/grid_distance.h"
#include "actor/envs/seeding.h"

namespace spirl::actor {
namespace {

// Picks a start and a goal whose shortest-path distance lies in the options' range; falls
// back to the farthest cell from the start when no cell is in range.
void PickStartGoal(const MazeLayout& layout, const MazeCollectOptions& options,
                   std::mt19937_64& rng, GridCell* start, GridCell* goal) {
  const std::vector<GridCell> free = layout.FreeCells();
  std::vector<GridCell> candidates;
  for (int attempt = 0; attempt < 16; ++attempt) {
    *start = free[UniformIndex(rng, static_cast<int>(free.size()))];
    const GridDistances distances(layout, *start);
    candidates.clear();
    for (const GridCell& cell : free) {
      const int d = distances.At(cell);
      if (d >= options.min_goal_distance && d <= options.max_goal_distance)
        candidates.push_back(cell);
    }
    if (!candidates.empty()) {
      *goal = candidates[UniformIndex(rng, static_cast<int>(candidates.size()))];
      return;
    }
    *goal = distances.Farthest();
  }
}

}  // namespace

uint64_t CollectLayoutId(uint64_t seed, int64_t layout_index) {
  return DeriveSeed(seed, static_cast<uint64_t>(layout_index));
}

StatusOr<LayoutEpisodes> RunLayoutEpisodes(const MazeCollectOptions& options,
                                           int64_t layout_index) {
  LayoutEpisodes out;
  out.layout_index = layout_index;
  out.layout_id = CollectLayoutId(options.seed, layout_index);
  SPIRL_ASSIGN_OR_RETURN(MazeLayout generated, CollectedLayout(options.maze, out.layout_id));
  auto layout = std::make_shared<const MazeLayout>(std::move(generated));

  MazeEnvOptions env_options = options.env;
  env_options.episode_length = options.max_steps;
  env_options.goal_radius = options.goal_tolerance;
  env_options.random_start_goal = false;
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<MazeEnv> env, MazeEnv::Create(layout, env_options));
  const int obs_dim = env->observation_spec().dim;
  std::vector<float> obs(obs_dim);
  std::mt19937_64 layout_rng(DeriveSeed(out.layout_id, 0x5eed));

  for (int e = 0; e < options.episodes_per_layout; ++e) {
    GridCell start, goal;
    PickStartGoal(*layout, options, layout_rng, &start, &goal);
    const uint64_t episode_seed = DeriveSeed(out.layout_id, static_cast<uint64_t>(e) + 1);
    env->SetStartGoal(start, goal);
    env->Reset(episode_seed, obs);
    WaypointController controller(*layout, goal, options.controller);
    std::mt19937_64 noise_rng(DeriveSeed(episode_seed, 1));

    dataset::Episode episode;
    episode.layout_id = out.layout_id;
    episode.seed = episode_seed;
    episode.observations.reserve(static_cast<size_t>(options.max_steps) * obs_dim);
    episode.actions.reserve(static_cast<size_t>(options.max_steps) * 2);
    episode.rewards.reserve(options.max_steps);
    bool reached = false;
    for (int t = 0; t < options.max_steps && !reached; ++t) {
      episode.observations.insert(episode.observations.end(), obs.begin(), obs.end());
      float action[2];
      controller.Act(env->x(), env->y(), env->vx(), env->vy(), noise_rng, action);
      episode.actions.insert(episode.actions.end(), action, action + 2);
      const StepResult result = env->Step(action, obs);
      episode.rewards.push_back(result.reward);
      reached = result.info.at_goal;
    }
    episode.success = reached;
    ++out.attempts;
    out.reached_goal += reached ? 1 : 0;
    if (episode.length() < options.min_steps) {
      ++out.dropped_short;
      continue;
    }
    out.kept.push_back(std::move(episode));
  }
  return out;
}

}  // namespace spirl::actor
