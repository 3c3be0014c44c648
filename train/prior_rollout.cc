#include "train/prior_rollout.h"

#include <cmath>
#include <optional>
#include <set>

#include "common/model/skill_executor.h"
#include "envs/episode_runner.h"
#include "envs/grid_distance.h"

namespace spirl::train {
namespace {

// One episode's start, goal and their distance in cells of path.
struct EpisodeGoal {
  envs::GridCell start, goal;
  int path_cells = 0;
};

// For RolloutGoal::kAtDistance: a uniform free start and, among the free cells whose path
// distance is the closest to `distance`, a uniform one.
EpisodeGoal StartAndGoalAtDistance(const envs::MazeLayout& layout,
                                   const std::vector<envs::GridCell>& free, int distance,
                                   nn::Rng* rng) {
  auto index = [&](size_t n) {
    return static_cast<size_t>(rng->UniformInt(0, static_cast<int>(n) - 1));
  };
  const envs::GridCell start = free[index(free.size())];
  const envs::GridDistances distances(layout, start);
  std::vector<envs::GridCell> best;
  int best_gap = -1;
  for (const envs::GridCell& cell : free) {
    const int d = distances.At(cell);
    if (d <= 0) continue;  // the start itself, or unreachable
    const int gap = std::abs(d - distance);
    if (best_gap < 0 || gap < best_gap) {
      best_gap = gap;
      best.clear();
    }
    if (gap == best_gap) best.push_back(cell);
  }
  if (best.empty()) return {start, start, 0};  // a one-cell component: the ball starts there
  const envs::GridCell goal = best[index(best.size())];
  return {start, goal, distances.At(goal)};
}

}  // namespace

const char* RolloutPolicyName(RolloutPolicy policy) {
  switch (policy) {
    case RolloutPolicy::kPrior:
      return "prior";
    case RolloutPolicy::kRandomSkill:
      return "random_z";
    case RolloutPolicy::kRandomAction:
      return "random_actions";
    case RolloutPolicy::kPersistentPrior:
      return "prior_persistent";
  }
  return "?";
}

nn::Vector PersistentPriorSample(const model::SkillExecutor& executor, std::span<const float> obs,
                                 const nn::Vector* previous, int candidates, nn::Rng* rng) {
  if (previous == nullptr) return executor.SamplePrior(obs, rng, /*deterministic=*/false);
  const nn::Matrix z = executor.SamplePriorColumns(obs, candidates, rng);
  Eigen::Index nearest = 0;
  (z.colwise() - *previous).colwise().squaredNorm().minCoeff(&nearest);
  return z.col(nearest);
}

StatusOr<std::vector<RolloutStats>> RunPriorRollouts(model::SkillModel* model,
                                                     const envs::MazeLayout& layout,
                                                     const envs::MazeEnvOptions& env_options,
                                                     const PriorRolloutOptions& options,
                                                     std::vector<envs::MazePanel>* panels) {
  if (options.goal == RolloutGoal::kLayout && (!layout.start() || !layout.goal()))
    return InvalidArgumentError("prior rollouts to the layout's goal: layout '" + layout.name() +
                                "' has no start 'S' and goal 'G'");
  if (options.goal == RolloutGoal::kAtDistance && options.goal_distance < 1)
    return InvalidArgumentError("prior rollouts: the goal distance must be at least 1 cell");
  envs::MazeEnvOptions env_opts = env_options;
  env_opts.random_start_goal = options.goal == RolloutGoal::kNone;
  env_opts.episode_length = options.steps;
  const std::vector<envs::GridCell> free = layout.FreeCells();
  auto layout_with_goal = std::make_shared<envs::MazeLayout>(layout);
  if (options.goal == RolloutGoal::kAtDistance && free.size() >= 2) {
    // Placeholders for Create; every episode sets its own start and goal.
    layout_with_goal->set_start(free[0]);
    layout_with_goal->set_goal(free[1]);
  }
  std::shared_ptr<const envs::MazeLayout> shared_layout = layout_with_goal;
  // Every policy plays the same episodes: their goals are drawn once.
  nn::Rng root(options.seed);
  std::vector<EpisodeGoal> goals;
  if (options.goal == RolloutGoal::kAtDistance) {
    for (int e = 0; e < options.episodes; ++e) {
      nn::Rng pair_rng = root.Fork("start_goal").Fork(static_cast<uint64_t>(e));
      goals.push_back(StartAndGoalAtDistance(layout, free, options.goal_distance, &pair_rng));
    }
  } else if (options.goal == RolloutGoal::kLayout) {
    const int cells = envs::GridDistances(layout, *layout.start()).At(*layout.goal());
    goals.assign(options.episodes, EpisodeGoal{*layout.start(), *layout.goal(), cells});
  }
  SPIRL_ASSIGN_OR_RETURN(auto env, envs::MazeEnv::Create(shared_layout, env_opts));
  SPIRL_ASSIGN_OR_RETURN(model::SkillExecutor executor,
                         model::SkillExecutor::Create(model, env->observation_spec()));
  const double free_cells = static_cast<double>(layout.FreeCells().size());
  const int action_dim = env->action_spec().dim;
  envs::EpisodeRunner skills(env.get(), &executor), flat(env.get(), nullptr);

  std::vector<RolloutStats> all;
  std::vector<RolloutPolicy> policies = {RolloutPolicy::kPrior, RolloutPolicy::kRandomSkill,
                                         RolloutPolicy::kRandomAction};
  if (options.persistence_candidates > 0) policies.push_back(RolloutPolicy::kPersistentPrior);
  for (RolloutPolicy policy : policies) {
    RolloutStats stats;
    stats.policy = policy;
    envs::MazePanel panel{layout, {}, ""};
    int reached = 0;
    for (int e = 0; e < options.episodes; ++e) {
      if (options.goal == RolloutGoal::kAtDistance)
        env->SetStartGoal(goals[e].start, goals[e].goal);
      // The same start states for every policy: episode e uses reset seed (seed, e).
      nn::Rng rng = root.Fork(RolloutPolicyName(policy)).Fork(static_cast<uint64_t>(e));
      envs::MazeTrajectory trajectory;
      double x0 = 0, y0 = 0, px = 0, py = 0, path = 0;
      int hits = 0, arrival = -1;
      bool touching = false;
      std::set<std::pair<int, int>> cells;
      std::optional<nn::Vector> previous_z;
      // Random actions are a flat policy (one every step); the others pick skills.
      const envs::EpisodePolicy pick = [&](std::span<const float> obs) -> nn::Vector {
        if (policy == RolloutPolicy::kRandomAction) {
          nn::Vector action(action_dim);
          for (int i = 0; i < action_dim; ++i) action(i) = rng.Uniform(-1.0f, 1.0f);
          return action;
        }
        if (policy == RolloutPolicy::kPersistentPrior) {
          previous_z = PersistentPriorSample(executor, obs, previous_z ? &*previous_z : nullptr,
                                             options.persistence_candidates, &rng);
          return *previous_z;
        }
        return policy == RolloutPolicy::kPrior
                   ? executor.SamplePrior(obs, &rng, /*deterministic=*/false)
                   : nn::Vector(rng.NormalMatrix(executor.latent_dim(), 1).col(0));
      };
      // The episode ends at options.steps (the env's episode_length).
      const envs::EpisodeObserver track = [&](int step, std::span<const float>) {
        const double x = env->x(), y = env->y();
        if (step == 0) {
          x0 = px = x;
          y0 = py = y;
          return;
        }
        path += std::hypot(x - px, y - py);
        px = x;
        py = y;
        const bool contact = env->data()->ncon > 0;
        if (contact && !touching) ++hits;
        touching = contact;
        cells.insert({static_cast<int>(std::floor(y)), static_cast<int>(std::floor(x))});
        if (options.goal != RolloutGoal::kNone && arrival < 0 && env->AtGoal()) arrival = step;
        trajectory.xy.push_back(static_cast<float>(x));
        trajectory.xy.push_back(static_cast<float>(y));
      };
      (policy == RolloutPolicy::kRandomAction ? flat : skills)
          .Run(nn::MixSeed(options.seed * 1000003ULL + static_cast<uint64_t>(e)), pick, track);
      stats.path_length += path / options.episodes;
      stats.displacement += std::hypot(px - x0, py - y0) / options.episodes;
      stats.wall_hits_per_100 += 100.0 * hits / options.steps / options.episodes;
      stats.cells_visited += static_cast<double>(cells.size()) / options.episodes;
      if (options.goal != RolloutGoal::kNone) {
        stats.goal_path_cells += static_cast<double>(goals[e].path_cells) / options.episodes;
        if (arrival >= 0) {
          ++reached;
          stats.steps_to_goal += arrival;
        }
      }
      panel.trajectories.push_back(std::move(trajectory));
    }
    stats.episodes = options.episodes;
    stats.coverage = stats.cells_visited / free_cells;
    stats.goal_reached = static_cast<double>(reached) / options.episodes;
    if (reached > 0) stats.steps_to_goal /= reached;
    char title[160];
    if (options.goal == RolloutGoal::kNone) {
      std::snprintf(title, sizeof(title), "%s: travel %.0f, reach %.1f, %.0f cells",
                    RolloutPolicyName(policy), stats.path_length, stats.displacement,
                    stats.cells_visited);
    } else {
      std::snprintf(title, sizeof(title), "%s: goal %d/%d, travel %.0f, %.0f cells",
                    RolloutPolicyName(policy), reached, options.episodes, stats.path_length,
                    stats.cells_visited);
    }
    panel.title = title;
    if (panels != nullptr) panels->push_back(std::move(panel));
    all.push_back(stats);
  }
  return all;
}

}  // namespace spirl::train
