#pragma once
// Prior rollouts: the reference authors' test of a skill prior, with no RL at all. Skills
// are drawn from the learned prior every H steps, decoded and executed in the maze; the
// agent's travel, wall contacts and maze coverage are compared with two baselines, uniform
// random actions and random skills z ~ N(0, I). A good prior moves along corridors.
// With a goal (the layout's S -> G, or a fresh start with a goal a fixed number of cells of
// path away), it also counts how often each policy's own episodes reach the goal: the
// chance that exploration with that policy ever sees the task's reward (issue #19).

#include <span>
#include <string>
#include <vector>

#include "common/model/skill_executor.h"
#include "common/model/skill_model.h"
#include "envs/maze_env.h"
#include "envs/maze_svg.h"

namespace spirl::train {

// kPersistentPrior (only with PriorRolloutOptions::persistence_candidates > 0): the same prior
// with momentum, a diagnostic of what directed sampling of it would explore (not a SPiRL
// policy): of `persistence_candidates` prior samples at each skill, the one nearest the
// previous skill.
enum class RolloutPolicy { kPrior, kRandomSkill, kRandomAction, kPersistentPrior };
const char* RolloutPolicyName(RolloutPolicy policy);

// Where episodes start and what counts as reaching a goal.
enum class RolloutGoal {
  kNone,        // a random free start per episode, no goal
  kLayout,      // the layout's own start S and goal G every episode (the downstream task)
  kAtDistance,  // a random free start and a goal `goal_distance` cells of path away
};

struct PriorRolloutOptions {
  int episodes = 10;  // per policy and layout
  int steps = 1000;   // low-level steps per episode
  uint64_t seed = 0;
  RolloutGoal goal = RolloutGoal::kNone;
  // kAtDistance: the goal is a free cell whose shortest-path distance from the start is the
  // closest to this (a random one among equals); RolloutStats says the distances it got.
  int goal_distance = 40;
  // > 0: also roll out kPersistentPrior with this many candidates per skill.
  int persistence_candidates = 0;
};

// kPersistentPrior's choice: without a previous skill, one prior sample (the same draw as
// SamplePrior); otherwise the nearest to `previous` (Euclidean, in z) of `candidates` samples.
nn::Vector PersistentPriorSample(const model::SkillExecutor& executor, std::span<const float> obs,
                                 const nn::Vector* previous, int candidates, nn::Rng* rng);

// Per-policy means over episodes.
struct RolloutStats {
  RolloutPolicy policy = RolloutPolicy::kPrior;
  int episodes = 0;
  double path_length = 0;        // cells travelled (sum of step lengths)
  double displacement = 0;       // straight-line start-to-end distance, cells
  double wall_hits_per_100 = 0;  // wall-contact onsets per 100 steps
  double cells_visited = 0;      // distinct free cells entered
  double coverage = 0;           // cells_visited / free cells of the layout
  // With a goal: the fraction of episodes whose ball came within the env's goal_radius of
  // the goal centre, the mean step of arrival over those, and the mean start-goal distance
  // in cells of path.
  double goal_reached = 0;
  double steps_to_goal = 0;
  double goal_path_cells = 0;
};

// Rolls out every policy on `layout` and returns their statistics, adding the trajectories
// of each policy to `panels` (one panel per policy). Episode e starts from the same state
// (and has the same goal) for every policy. kInvalidArgument for kLayout on a layout without
// S and G, or a goal_distance below 1.
StatusOr<std::vector<RolloutStats>> RunPriorRollouts(model::SkillModel* model,
                                                     const envs::MazeLayout& layout,
                                                     const envs::MazeEnvOptions& env_options,
                                                     const PriorRolloutOptions& options,
                                                     std::vector<envs::MazePanel>* panels);

}  // namespace spirl::train
