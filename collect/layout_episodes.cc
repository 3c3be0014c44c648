#include "collect/layout_episodes.h"

#include <cmath>

#include "collect/maze_dataset_meta.h"
#include "envs/grid_distance.h"
#include "envs/seeding.h"

namespace spirl::collect {
namespace {

// Picks a start and a goal whose shortest-path distance lies in the options' range; falls
// back to the farthest cell from the start when no cell is in range.
void PickStartGoal(const envs::MazeLayout& layout, const MazeCollectOptions& options,
                   std::mt19937_64& rng, envs::GridCell* start, envs::GridCell* goal) {
  const std::vector<envs::GridCell> free = layout.FreeCells();
  std::vector<envs::GridCell> candidates;
  for (int attempt = 0; attempt < 16; ++attempt) {
    *start = free[envs::UniformIndex(rng, static_cast<int>(free.size()))];
    const envs::GridDistances distances(layout, *start);
    candidates.clear();
    for (const envs::GridCell& cell : free) {
      const int d = distances.At(cell);
      if (d >= options.min_goal_distance && d <= options.max_goal_distance)
        candidates.push_back(cell);
    }
    if (!candidates.empty()) {
      *goal = candidates[envs::UniformIndex(rng, static_cast<int>(candidates.size()))];
      return;
    }
    *goal = distances.Farthest();
  }
}

}  // namespace

uint64_t CollectLayoutId(uint64_t seed, int64_t layout_index) {
  return envs::DeriveSeed(seed, static_cast<uint64_t>(layout_index));
}

StatusOr<LayoutEpisodes> RunLayoutEpisodes(const MazeCollectOptions& options,
                                           int64_t layout_index) {
  LayoutEpisodes out;
  out.layout_index = layout_index;
  out.layout_id = CollectLayoutId(options.seed, layout_index);
  SPIRL_ASSIGN_OR_RETURN(envs::MazeLayout generated, CollectedLayout(options.maze, out.layout_id));
  auto layout = std::make_shared<const envs::MazeLayout>(std::move(generated));

  envs::MazeEnvOptions env_options = options.env;
  env_options.episode_length = options.max_steps;
  env_options.goal_radius = options.goal_tolerance;
  env_options.random_start_goal = false;
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<envs::MazeEnv> env,
                         envs::MazeEnv::Create(layout, env_options));
  const int obs_dim = env->observation_spec().dim;
  std::vector<float> obs(obs_dim);
  std::mt19937_64 layout_rng(envs::DeriveSeed(out.layout_id, 0x5eed));

  for (int e = 0; e < options.episodes_per_layout; ++e) {
    envs::GridCell start, goal;
    PickStartGoal(*layout, options, layout_rng, &start, &goal);
    const uint64_t episode_seed = envs::DeriveSeed(out.layout_id, static_cast<uint64_t>(e) + 1);
    env->SetStartGoal(start, goal);
    env->Reset(episode_seed, obs);
    WaypointController controller(*layout, goal, options.controller);
    std::mt19937_64 noise_rng(envs::DeriveSeed(episode_seed, 1));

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
      const envs::StepResult result = env->Step(action, obs);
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

}  // namespace spirl::collect
