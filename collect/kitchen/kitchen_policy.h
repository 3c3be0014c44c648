#pragma once
// The scripted kitchen policy that makes the kitchen dataset: a waypoint state machine per
// subtask of its plan, each rise to a travel height, move above the object, descend
// (slowly near contact), then
//   microwave    close on the handle, pull it along the door's arc, open;
//   kettle       close on the handle bar, lift, carry above the burner, lower, open;
//   burner_knob  push the fin with the closed fingers along the knob's arc;
//   light_switch push the lever along the slide with the closed fingers;
// then back off and rise. Arcs are closed-loop: each step aims a little ahead of where the
// door / knob is now. It reads the true state from the environment and adds Gaussian
// action noise. Not thread-safe: one policy per environment and thread.

#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "envs/kitchen/kitchen_env.h"

namespace spirl::collect {

// Settings of the scripted policy.
struct KitchenPolicyOptions {
  double action_noise = 0.1;    // Gaussian std added to each action component
  double travel_z = 0.34;       // end-effector height between objects (tips 26 cm up)
  double slow_zone = 0.04;      // within this distance of a descent target ...
  double slow_speed = 0.35;     // ... actions are limited to this magnitude
  double work_speed = 0.5;      // limit while pulling, carrying the kettle low, pushing
  double velocity_gain = 0.02;  // s: damping term of the position controller
  double door_goal = 0.85;      // rad the script opens the door to (goal 0.6)
  double knob_goal = 1.0;       // rad the script turns the knob to (goal 0.7)
  double switch_goal = 0.07;    // m the script slides the switch to (goal 0.05)
  double door_lead = 0.15;      // rad the handle target runs ahead of the door
  double knob_lead = 0.3;       // rad the push target runs ahead of the knob
  int close_steps = 5;
  int open_steps = 4;
  int phase_timeout = 50;  // steps one phase may take before the subtask is abandoned
};

// Per-subtask counts of one policy (index: kitchen::Subtask).
struct KitchenSubtaskCounts {
  std::array<int64_t, envs::kitchen::kNumSubtasks> attempted{}, succeeded{};
};

// Drives one KitchenEnv through a plan of subtasks.
class KitchenScriptedPolicy {
 public:
  KitchenScriptedPolicy(std::vector<envs::kitchen::Subtask> plan,
                        const KitchenPolicyOptions& options);

  // A random plan: between min_size and max_size distinct subtasks in a random order. With
  // max_target_run > 0, plans holding more than that many consecutive subtasks of the
  // target order (kitchen::kAllSubtasks) are redrawn; 0 = any order.
  static std::vector<envs::kitchen::Subtask> RandomPlan(int min_size, int max_size,
                                                        std::mt19937_64& rng,
                                                        int max_target_run = 0);

  // The length of the longest stretch of `plan` that follows the target order, e.g. 2 for
  // (light_switch, microwave, kettle); 0 for an empty plan.
  static int LongestTargetRun(const std::vector<envs::kitchen::Subtask>& plan);

  // The next action (4 floats) for the environment's current state; noise from `rng`.
  void Act(const envs::KitchenEnv& env, std::mt19937_64& rng, float* action);

  // The episode ended before the plan did (the environment ended it): the subtask in
  // progress counts as succeeded if its goal holds now; later ones are not attempted.
  void EndEpisode(const envs::KitchenEnv& env);

  // True once every subtask of the plan has finished (succeeded or abandoned) and the end
  // effector rose.
  bool finished() const { return index_ >= static_cast<int>(plan_.size()); }
  const std::vector<envs::kitchen::Subtask>& plan() const { return plan_; }
  // Subtasks begun, and those whose goal held when their script ended.
  const KitchenSubtaskCounts& counts() const { return counts_; }

 private:
  enum class Phase {
    kRise,
    kOver,
    kDescend,
    kClose,
    kWork,
    kLift,
    kCarry,
    kLower,
    kOpen,
    kBackOff,
    kRetreat
  };
  struct Target {
    double x = 0, y = 0, z = 0, grip = -1, limit = 1;
  };
  void Enter(Phase phase);
  double ReachTolerance(const envs::KitchenEnv& env) const;  // m; grows with the action noise
  void Finish(const envs::KitchenEnv& env);
  Target Plan(const envs::KitchenEnv& env);  // advances phases; the waypoint of this step
  // The shared start of every script: rise, move above (ax, ay), descend to az with the
  // fingers at `grip`, then enter `next`; nullopt once past these phases.
  std::optional<Target> Approach(const envs::KitchenEnv& env, double ax, double ay, double az,
                                 double grip, Phase next);
  // Open at hold_*, rise to the travel height, finish the subtask; nullopt in other phases.
  std::optional<Target> Release(const envs::KitchenEnv& env);
  Target Microwave(const envs::KitchenEnv& env);
  Target Kettle(const envs::KitchenEnv& env);
  Target Knob(const envs::KitchenEnv& env);
  Target Switch(const envs::KitchenEnv& env);

  std::vector<envs::kitchen::Subtask> plan_;
  KitchenPolicyOptions options_;
  int index_ = 0;  // into plan_
  Phase phase_ = Phase::kRise;
  int phase_steps_ = 0;
  double hold_x_ = 0, hold_y_ = 0, hold_z_ = 0;  // where kClose / kOpen / kBackOff hold
  double carry_dx_ = 0, carry_dy_ = 0;           // end effector minus kettle, after the lift
  KitchenSubtaskCounts counts_;
};

}  // namespace spirl::collect
