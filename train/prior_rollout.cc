#include "train/prior_rollout.h"

#include <cmath>
#include <set>

#include "common/model/skill_executor.h"
#include "envs/episode_runner.h"

namespace spirl::train {

const char* RolloutPolicyName(RolloutPolicy policy) {
  switch (policy) {
    case RolloutPolicy::kPrior:
      return "prior";
    case RolloutPolicy::kRandomSkill:
      return "random_z";
    case RolloutPolicy::kRandomAction:
      return "random_actions";
  }
  return "?";
}

StatusOr<std::vector<RolloutStats>> RunPriorRollouts(model::SkillModel* model,
                                                     const envs::MazeLayout& layout,
                                                     const envs::MazeEnvOptions& env_options,
                                                     const PriorRolloutOptions& options,
                                                     std::vector<envs::MazePanel>* panels) {
  envs::MazeEnvOptions env_opts = env_options;
  env_opts.random_start_goal = true;
  env_opts.episode_length = options.steps;
  auto shared_layout = std::make_shared<const envs::MazeLayout>(layout);
  SPIRL_ASSIGN_OR_RETURN(auto env, envs::MazeEnv::Create(shared_layout, env_opts));
  SPIRL_ASSIGN_OR_RETURN(model::SkillExecutor executor,
                         model::SkillExecutor::Create(model, env->observation_spec()));
  const double free_cells = static_cast<double>(layout.FreeCells().size());
  const int action_dim = env->action_spec().dim;
  envs::EpisodeRunner skills(env.get(), &executor), flat(env.get(), nullptr);

  std::vector<RolloutStats> all;
  nn::Rng root(options.seed);
  for (RolloutPolicy policy :
       {RolloutPolicy::kPrior, RolloutPolicy::kRandomSkill, RolloutPolicy::kRandomAction}) {
    RolloutStats stats;
    stats.policy = policy;
    envs::MazePanel panel{layout, {}, ""};
    for (int e = 0; e < options.episodes; ++e) {
      // The same start states for every policy: episode e uses reset seed (seed, e).
      nn::Rng rng = root.Fork(RolloutPolicyName(policy)).Fork(static_cast<uint64_t>(e));
      envs::MazeTrajectory trajectory;
      double x0 = 0, y0 = 0, px = 0, py = 0, path = 0;
      int hits = 0;
      bool touching = false;
      std::set<std::pair<int, int>> cells;
      // Random actions are a flat policy (one every step); the others pick skills.
      const envs::EpisodePolicy pick = [&](std::span<const float> obs) -> nn::Vector {
        if (policy == RolloutPolicy::kRandomAction) {
          nn::Vector action(action_dim);
          for (int i = 0; i < action_dim; ++i) action(i) = rng.Uniform(-1.0f, 1.0f);
          return action;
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
        trajectory.xy.push_back(static_cast<float>(x));
        trajectory.xy.push_back(static_cast<float>(y));
      };
      (policy == RolloutPolicy::kRandomAction ? flat : skills)
          .Run(nn::MixSeed(options.seed * 1000003ULL + static_cast<uint64_t>(e)), pick, track);
      stats.path_length += path / options.episodes;
      stats.displacement += std::hypot(px - x0, py - y0) / options.episodes;
      stats.wall_hits_per_100 += 100.0 * hits / options.steps / options.episodes;
      stats.cells_visited += static_cast<double>(cells.size()) / options.episodes;
      panel.trajectories.push_back(std::move(trajectory));
    }
    stats.episodes = options.episodes;
    stats.coverage = stats.cells_visited / free_cells;
    char title[160];
    std::snprintf(title, sizeof(title), "%s: travel %.0f, reach %.1f, %.0f cells",
                  RolloutPolicyName(policy), stats.path_length, stats.displacement,
                  stats.cells_visited);
    panel.title = title;
    if (panels != nullptr) panels->push_back(std::move(panel));
    all.push_back(stats);
  }
  return all;
}

}  // namespace spirl::train
