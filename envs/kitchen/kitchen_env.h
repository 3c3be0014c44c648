#pragma once
// The kitchen manipulation environment (issue #9; MuJoCo scene of kitchen_mjcf.h): an end
// effector with a parallel gripper opens a microwave door, puts a kettle onto a burner,
// turns a burner knob and flips a light switch. Actions (4 floats in [-1, 1]): dx, dy, dz
// move the end effector's servo targets by action_scale metres per control step from its
// current position (0 holds still); grip maps linearly onto the finger servo target,
// -1 fully open ... +1 closed (the closed target lies beyond the joint limit, so a grasp
// squeezes at the 15 N force limit).
//
// Observation (float32, 27 + 4 with observe_completion; named parts):
//   [0, 3)    "ee_position"      x, y, z of the end effector (m)
//   [3, 6)    "ee_velocity"      its velocity
//   [6, 7)    "finger_opening"   distance between the plates' inner faces (m)
//   [7, 8)    "finger_velocity"  its rate
//   [8, 10)   "microwave"        door angle (rad, 0 closed), angular velocity
//   [10, 23)  "kettle"           centre x, y, z, orientation quaternion w, x, y, z, linear
//                                velocity (3), angular velocity (3)
//   [23, 25)  "burner_knob"      knob angle (rad), angular velocity
//   [25, 27)  "light_switch"     lever slide (m), velocity
//   [27, 31)  "completed"        1 for each subtask (microwave, kettle, burner_knob,
//                                light_switch order) that has been at its goal this episode,
//                                rewarded or not (with ordered_rewards a subtask done out of
//                                order is completed but not yet rewarded; in the data, which
//                                rewards any order, the two agree)
// Reward: +1 the first time each subtask of `tasks` reaches its goal (kitchen_subtasks.h);
// with ordered_rewards only the next unrewarded subtask of `tasks` can earn it. With
// strict_order (the target task) a subtask of `tasks` that reaches its goal before its turn
// breaks the sequence: nothing more is rewarded this episode, so the reward counts the
// target order's prefix done in order. Without strict_order a later subtask already at its
// goal is rewarded as soon as it becomes next. Metric: subtasks completed (rewarded).
// Episodes end when every subtask of `tasks` is rewarded or the sequence is broken (unless
// end_when_done is off; StepInfo::success is set either way), after episode_length steps
// (truncated), when the kettle leaves
// the workspace, or on a physics failure (NaN, excessive speed, a MuJoCo instability
// warning), which adds failure_penalty.

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "common/status.h"
#include "env_spec/kitchen/kitchen_env_config.h"
#include "env_spec/kitchen/kitchen_mjcf.h"
#include "env_spec/kitchen/kitchen_subtasks.h"
#include "envs/env.h"
#include "envs/mujoco_handles.h"

namespace spirl::envs {

// Where the end effector starts (before start_noise).
inline constexpr double kKitchenEeStartX = 0.0, kKitchenEeStartY = -0.05, kKitchenEeStartZ = 0.3;

// One kitchen scene. Owns its mjData; shares the read-only compiled model.
class KitchenEnv : public Env {
 public:
  // kInvalidArgument naming a bad option. `model` may be shared (SharedModel()); null =
  // the process-wide model.
  static StatusOr<std::unique_ptr<KitchenEnv>> Create(const KitchenEnvOptions& options = {},
                                                      SharedMjModel model = nullptr);
  // The process-wide compiled model (compiled once).
  static SharedMjModel SharedModel();

  const ObsSpec& observation_spec() const override { return obs_spec_; }
  const ActionSpec& action_spec() const override { return action_spec_; }
  void Reset(uint64_t seed, std::span<float> obs) override;
  StepResult Step(std::span<const float> action, std::span<float> obs) override;
  // subtasks_completed().
  std::optional<double> episode_score() const override { return subtasks_completed(); }

  // Hand-set scenes (tests, demos), after Reset: each puts a joint somewhere at rest
  // (velocities zeroed) and updates the kinematics; WriteObservation gives the matching
  // observation.
  void SetDoorAngle(double angle);
  void PlaceKettle(double x, double y, double z = kitchen::kKettleRestZ);
  void SetKnobAngle(double angle);
  void SetSwitchPosition(double position);
  void PlaceEndEffector(double x, double y, double z, double finger_opening);
  void WriteObservation(std::span<float> obs) const;

  const KitchenEnvOptions& options() const { return options_; }
  double ee(int axis) const { return data_->qpos[ee_qpos_[axis]]; }
  double ee_velocity(int axis) const { return data_->qvel[ee_dof_[axis]]; }
  double finger_opening() const;
  double door_angle() const { return data_->qpos[door_qpos_]; }
  double kettle(int axis) const { return data_->qpos[kettle_qpos_ + axis]; }
  double knob_angle() const { return data_->qpos[knob_qpos_]; }
  double switch_position() const { return data_->qpos[switch_qpos_]; }
  kitchen::ObjectState object_state() const;
  // Whether the subtask's goal holds now (whether or not it is a target or rewarded).
  bool AtGoal(kitchen::Subtask subtask) const;
  // Whether the subtask was rewarded this episode.
  bool rewarded(kitchen::Subtask subtask) const { return rewarded_[static_cast<int>(subtask)]; }
  // Whether a target subtask reached its goal out of turn this episode (strict_order).
  bool sequence_broken() const { return sequence_broken_; }
  int subtasks_completed() const { return completed_; }
  bool physics_failed() const { return physics_failed_; }
  bool kettle_left_workspace() const { return left_workspace_; }
  int step_count() const { return step_; }
  bool done() const { return done_; }
  const mjModel* model() const { return model_.get(); }
  const SharedMjModel& shared_model() const { return model_; }
  const mjData* data() const { return data_.get(); }

 private:
  KitchenEnv(const KitchenEnvOptions& options, SharedMjModel model);
  bool PhysicsHealthy() const;
  bool KettleInWorkspace() const;
  float CreditSubtasks();
  void ZeroVelocitiesAndForward();

  KitchenEnvOptions options_;
  SharedMjModel model_;
  MjDataPtr data_;
  ObsSpec obs_spec_;
  ActionSpec action_spec_;
  std::array<int, 3> ee_qpos_{}, ee_dof_{};
  int finger_qpos_ = 0, finger_dof_ = 0;
  int door_qpos_ = 0, door_dof_ = 0, kettle_qpos_ = 0, kettle_dof_ = 0;
  int knob_qpos_ = 0, knob_dof_ = 0, switch_qpos_ = 0, switch_dof_ = 0;
  double ee_weight_ = 0.0;  // N, cancelled through qfrc_applied on the z slide
  std::array<bool, kitchen::kNumSubtasks> rewarded_{};
  bool sequence_broken_ = false;
  std::array<bool, kitchen::kNumSubtasks> reached_{};  // at its goal at some step end
  int completed_ = 0;
  int step_ = 0;
  bool success_ = false, done_ = false, physics_failed_ = false, left_workspace_ = false;
  std::mt19937_64 rng_;
};

}  // namespace spirl::envs
