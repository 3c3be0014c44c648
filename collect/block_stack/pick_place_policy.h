#pragma once
// The scripted pick-and-place policy that makes the block-stacking dataset: for each
// placement of its plan (block b onto block t) it rises to a travel height, moves above b,
// descends (slowing near the grasp height), closes, lifts, moves above t, lowers b slowly
// onto t's top, opens and rises again. It reads the true state from the environment and
// varies its paths with Gaussian action noise and/or, as the reference's demonstrations do,
// with a random via point on each travel move. Not thread-safe: one policy per environment
// and thread.

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "envs/block_stack/block_stack_env.h"

namespace spirl::collect {

// One tower of the plan: blocks[0] stays where it is, blocks[k] goes onto blocks[k - 1],
// from k = first on (blocks[1 .. first - 1] already stand on the tower: a continued tower).
struct TowerPlan {
  std::vector<int> blocks;
  int first = 1;
};

// Settings of the scripted policy.
struct PickPlaceOptions {
  double action_noise = 0.1;  // Gaussian std added to each action component
  // > 0: each move at travel height (above the block, above the tower) first heads for a via
  // point a uniform 20-80% of the way along, raised by a uniform [0, via_point_offset] times
  // the move's length (the reference's "disturbed subgoals", 0.2, which also lower; here only
  // up, as the travel height clears the blocks by a few cm); 0 = straight moves.
  double via_point_offset = 0.0;
  double via_point_tolerance = 0.01;  // m: a via point counts as reached this close
  double travel_clearance = 0.04;     // carried block's bottom above the highest block top
  double grasp_depth = 0.015;         // fingertips this far below the block centre when closing
  double release_gap = 0.004;         // carried block's bottom above the tower top when opening
  double slow_zone = 0.04;            // within this distance of a descent target ...
  double slow_speed = 0.35;           // ... actions are limited to this magnitude
  double velocity_gain = 0.01;        // s: damping term of the position controller
  int close_steps = 8;
  int open_steps = 6;
  int phase_timeout = 60;  // steps one phase may take before the placement fails
};

// Outcome of a finished tower.
enum class TowerOutcome { kBuilt, kFailed };

// Drives one BlockStackEnv through a plan of towers.
class PickPlacePolicy {
 public:
  PickPlacePolicy(std::vector<TowerPlan> plan, const PickPlaceOptions& options);

  // A random plan over `num_blocks` blocks: shuffled blocks cut into towers of heights
  // drawn uniformly from [min_height, max_height] (a last tower may be cut short; a single
  // leftover block is no tower).
  static std::vector<TowerPlan> RandomPlan(int num_blocks, int min_height, int max_height,
                                           std::mt19937_64& rng);
  // 0 .. num_blocks - 1 in a uniformly random order (Fisher-Yates, as RandomPlan draws it).
  static std::vector<int> ShuffledBlocks(int num_blocks, std::mt19937_64& rng);

  // The next action (3 floats) for the environment's current state; noise from `rng`.
  void Act(const envs::BlockStackEnv& env, std::mt19937_64& rng, float* action);
  // The last action Act gave, before its action noise (the same when action_noise is 0):
  // what the scripted policy meant to do in the state it saw.
  const std::array<float, 3>& clean_action() const { return clean_action_; }

  // True once every tower of the plan has finished (built or failed) and the gripper rose.
  bool finished() const { return tower_ >= static_cast<int>(plan_.size()); }
  int towers_attempted() const { return attempted_; }  // towers whose first placement began
  int towers_built() const { return built_; }
  int towers_failed() const { return failed_; }
  int placements_done() const { return placements_; }  // blocks put down where planned

 private:
  enum class Phase {
    kRise,
    kOverBlock,
    kDescend,
    kClose,
    kLift,
    kOverTower,
    kLower,
    kOpen,
    kRetreat
  };
  void Enter(Phase phase);
  void FinishPlacement(const envs::BlockStackEnv& env, bool ok);
  double TravelHeight(const envs::BlockStackEnv& env) const;

  std::vector<TowerPlan> plan_;
  PickPlaceOptions options_;
  int tower_ = 0;  // index into plan_
  int level_ = 1;  // placing plan_[tower_].blocks[level_] onto blocks[level_ - 1]
  Phase phase_ = Phase::kRise;
  int phase_steps_ = 0;
  double hold_y_ = 0.0;  // where kClose / kOpen hold the gripper
  double hold_z_ = 0.0;
  double carry_offset_ = 0.0;  // gripper z minus carried block centre z, measured at lift
  bool via_active_ = false;    // heading for (via_y_, via_z_) before the phase's own target
  double via_y_ = 0.0, via_z_ = 0.0;
  int attempted_ = 0, built_ = 0, failed_ = 0, placements_ = 0;
  std::array<float, 3> clean_action_ = {0.0f, 0.0f, 0.0f};
};

}  // namespace spirl::collect
