#pragma once
// The planar block-stacking environment (SPiRL's block stacking, MuJoCo physics of
// block_stack_mjcf.h). A 2-D gripper moves in the y-z plane above a table with N blocks in
// a row. Action (3 floats in [-1, 1]): dy, dz move the base servos' targets by
// action_scale metres per control step from the current position (so 0 holds still); grip
// maps linearly onto the finger servo target, -1 fully open ... +1 closed (squeezing).
//
// Observation (float32, 8 + 3N; 41 for 11 blocks, the paper's layout):
//   [0, 3)        "gripper_position"  x (always 0: the scene is planar), y, z of the base
//   [3, 6)        "gripper_velocity"  vx (0), vy, vz
//   [6, 7)        "gripper_angle"     always 0 (this gripper does not rotate; kept for the
//                                     paper's layout)
//   [7, 8)        "finger_opening"    distance between the finger plates' inner faces (m)
//   [8, 8 + 3N)   "blocks"            x (0), y, z of every block centre, block 0 first
//   [8 + 3N, +2K) "nearby_blocks"     the agent-centric local view (K = nearby_blocks, default
//                                     4; absent when 0): dy, dz of the K block centres nearest
//                                     to the gripper base, relative to it, nearest first. It
//                                     reads the same whatever the number of blocks, so a prior
//                                     learned on 5-block data can run on the 11-block task
//                                     (the reference's prior sees a local image for the same
//                                     reason).
//   [.., +C*C)    "local_view"        (C = local_view_cells; absent when 0) a C x C occupancy
//                                     window of local_view_cell metre cells centred on the
//                                     gripper base: each cell's covered fraction (blocks as
//                                     axis-aligned squares, plus the table below z = 0),
//                                     row-major from the lowest row, y increasing in a row.
//   [.., +3)      "tower_top"         (when tower_top) dy, dz from the gripper base to the top
//                                     block of the highest supported stack (ties: nearest the
//                                     gripper), and the stack's height in blocks.
//   [.., +3N)     "reward_flags"      (when reward_flags) per block: grasped, sticky lift flag,
//                                     sticky above-another flag (1 or 0; the flags stay 0
//                                     without sticky_lift_flags): the reward's hidden state.
//   [.., +1)      "time_left"         (when time_left) the fraction of the episode's steps
//                                     still to come: 1 after Reset, 0 after the last step.
// Reward per step (the reference's HighStackBlockStackEnv): level_reward (4) x the counted
// tower's height in block sizes (the bottom of its highest block) + for every block: 2 if it
// is lifted above another block, else 1 if it is lifted. With require_grasp (default) only
// grasped blocks (held between both fingers while lifted for grasp_steps = 5 consecutive
// steps, then for the rest of the episode) count in the height and earn the lift terms, so
// a pushed heap earns nothing; with sticky_lift_flags a block keeps its lift term once
// earned (the reference's code), otherwise the terms are of the current step.
// Metric (the episode score): stacked blocks = the counted tower's height in block sizes at
// the END of the episode (the reference's final_height); a base block with N grasped blocks
// placed on it scores N. Success: the score reached success_stacked_blocks at some step.
// Episodes end after episode_length steps (truncated), when a block leaves the workspace, or
// on a physics failure (NaN / MuJoCo instability warning), which adds failure_penalty.

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "common/status.h"
#include "env_spec/block_stack/block_stack_env_config.h"
#include "env_spec/block_stack/block_stack_mjcf.h"
#include "envs/block_stack/tower_metrics.h"
#include "envs/env.h"
#include "envs/mujoco_handles.h"

namespace spirl::envs {

// One block-stacking scene. Owns its mjData; shares the read-only compiled model.
class BlockStackEnv : public Env {
 public:
  // kInvalidArgument naming a bad option. `model` may be shared between environments with
  // the same num_blocks (from shared_model()); when null a process-wide model is used.
  static StatusOr<std::unique_ptr<BlockStackEnv>> Create(const BlockStackEnvOptions& options,
                                                         SharedMjModel model = nullptr);
  // The process-wide compiled model for `num_blocks` blocks (compiled once per count).
  static SharedMjModel ModelFor(int num_blocks);

  const ObsSpec& observation_spec() const override { return obs_spec_; }
  const ActionSpec& action_spec() const override { return action_spec_; }
  void Reset(uint64_t seed, std::span<float> obs) override;
  StepResult Step(std::span<const float> action, std::span<float> obs) override;
  // stacked_blocks() after the last step.
  std::optional<double> episode_score() const override { return stacked_blocks(); }

  // Hand-placed scenes (tests, demos): after Reset, put block i / the gripper somewhere at
  // rest, then call WriteObservation for the matching observation. Velocities are zeroed.
  void PlaceBlock(int i, double y, double z, double angle = 0.0);
  void PlaceGripper(double y, double z, double opening);
  void WriteObservation(std::span<float> obs) const;
  // Copies the physics, the grasp and lift bookkeeping, the step count and the noise stream.
  // kInvalidArgument unless `other` is a BlockStackEnv with the same model and block count.
  Status CopyStateFrom(const Env& other) override;

  const BlockStackEnvOptions& options() const { return options_; }
  int num_blocks() const { return options_.num_blocks; }
  double gripper_y() const { return data_->qpos[qpos_y_]; }
  double gripper_z() const { return data_->qpos[qpos_z_]; }
  double gripper_vy() const { return data_->qvel[dof_y_]; }
  double gripper_vz() const { return data_->qvel[dof_z_]; }
  double finger_opening() const;
  BlockCentre block(int i) const;
  double block_angle(int i) const;
  std::vector<BlockCentre> blocks() const;
  // Whether both finger plates touch block i now.
  bool Grasping(int i) const;
  // Tower facts of the current scene (tolerances from the block size).
  TowerState tower_state() const;
  const TowerTolerances& tolerances() const { return tolerances_; }
  // The counted tower's height in block sizes after the last step, and its maximum over the
  // episode so far.
  double stacked_blocks() const { return stacked_; }
  double max_stacked_blocks() const { return max_stacked_; }
  bool grasped(int i) const { return grasped_[i]; }  // block i was grasped this episode
  bool physics_failed() const { return physics_failed_; }
  bool block_left_workspace() const { return left_workspace_; }
  int step_count() const { return step_; }
  bool done() const { return done_; }
  const mjModel* model() const { return model_.get(); }
  const SharedMjModel& shared_model() const { return model_; }
  const mjData* data() const { return data_.get(); }

 private:
  BlockStackEnv(const BlockStackEnvOptions& options, SharedMjModel model);
  void PlaceBlocks();
  bool PhysicsHealthy() const;
  bool BlocksInWorkspace() const;
  float ComputeReward(const TowerState& tower);
  // The tower's height in block sizes, counting only grasped blocks under require_grasp.
  double CountedStackedBlocks(const TowerState& tower) const;
  void WriteNearbyBlocks(float* out) const;  // 2 * nearby_blocks floats
  void WriteLocalView(float* out) const;     // local_view_cells^2 floats
  void WriteTowerTop(float* out) const;      // 3 floats

  BlockStackEnvOptions options_;
  SharedMjModel model_;
  MjDataPtr data_;
  ObsSpec obs_spec_;
  ActionSpec action_spec_;
  TowerTolerances tolerances_;
  int qpos_y_ = 0, qpos_z_ = 0, dof_y_ = 0, dof_z_ = 0, qpos_finger_ = 0;
  int finger_geom_left_ = 0, finger_geom_right_ = 0;
  std::vector<int> block_qpos_;  // qpos address of block i's y slide (z, angle follow)
  std::vector<int> block_dof_;
  std::vector<int> block_geom_;
  double gripper_weight_ = 0.0;  // N, cancelled through qfrc_applied on the z slide
  std::vector<bool> grasped_, lift_flag_, above_flag_;
  int step_ = 0;
  std::vector<int> grasp_run_;  // consecutive steps held between both fingers while lifted
  double stacked_ = 0, max_stacked_ = 0;
  bool success_ = false, done_ = false, physics_failed_ = false, left_workspace_ = false;
  std::mt19937_64 rng_;
};

}  // namespace spirl::envs
