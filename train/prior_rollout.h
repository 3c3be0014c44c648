#pragma once
// Prior rollouts: the reference authors' test of a skill prior, with no RL at all. Skills
// are drawn from the learned prior every H steps, decoded and executed in the maze; the
// agent's travel, wall contacts and maze coverage are compared with two baselines, uniform
// random actions and random skills z ~ N(0, I). A good prior moves along corridors.

#include <string>
#include <vector>

#include "common/model/skill_model.h"
#include "envs/maze_env.h"
#include "envs/maze_svg.h"

namespace spirl::train {

enum class RolloutPolicy { kPrior, kRandomSkill, kRandomAction };
const char* RolloutPolicyName(RolloutPolicy policy);

struct PriorRolloutOptions {
  int episodes = 10;  // per policy and layout
  int steps = 1000;   // low-level steps per episode
  uint64_t seed = 0;
};

// Per-policy means over episodes.
struct RolloutStats {
  RolloutPolicy policy = RolloutPolicy::kPrior;
  int episodes = 0;
  double path_length = 0;        // cells travelled (sum of step lengths)
  double displacement = 0;       // straight-line start-to-end distance, cells
  double wall_hits_per_100 = 0;  // wall-contact onsets per 100 steps
  double cells_visited = 0;      // distinct free cells entered
  double coverage = 0;           // cells_visited / free cells of the layout
};

// Rolls out every policy on `layout` (random free start per episode) and returns their
// statistics, adding the trajectories of each policy to `panels` (one panel per policy).
StatusOr<std::vector<RolloutStats>> RunPriorRollouts(model::SkillModel* model,
                                                     const envs::MazeLayout& layout,
                                                     const envs::MazeEnvOptions& env_options,
                                                     const PriorRolloutOptions& options,
                                                     std::vector<envs::MazePanel>* panels);

}  // namespace spirl::train
