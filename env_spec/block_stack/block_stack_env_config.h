#pragma once
// BlockStackEnvConfig (proto/block_stack.proto) <-> BlockStackEnvOptions: documented
// defaults for zero/unset fields, and the fully explicit config of a set of options; and
// the observation and action specs of a set of options, without building an environment.

#include "common/obs/obs_spec.h"
#include "common/status.h"
#include "env_spec/action_spec.h"
#include "env_spec/block_stack/block_stack_mjcf.h"
#include "proto/block_stack.pb.h"

namespace spirl::envs {

// Where blocks start.
enum class BlockPlacement {
  kRow,     // evenly spaced by row_spacing, centred on y = 0 (the 11-block target task)
  kRandom,  // uniform in [-placement_half_width, +], centres at least min_block_gap apart
};

// Episode, action and reward settings; the defaults are the 11-block target task.
struct BlockStackEnvOptions {
  int num_blocks = 11;
  int episode_length = 1000;
  // 10 physics steps of 2 ms: 50 control steps per second (20 s target episodes).
  int frame_skip = 10;
  double action_scale = 0.03;  // metres of servo target per control step at |a| = 1
  BlockPlacement placement = BlockPlacement::kRow;
  double row_spacing = 0.12;
  double placement_half_width = 0.6;
  double min_block_gap = 0.12;
  double gripper_start_y = 0.0;
  double gripper_start_z = 0.3;
  bool random_gripper_start = false;  // y uniform in the placement range instead
  // Only blocks that were grasped (held between both fingers while lifted for grasp_steps
  // consecutive steps) earn the lift terms and count in the tower's height (the reference).
  bool require_grasp = true;
  int grasp_steps = 5;
  double level_reward = 4.0;  // per block size of the counted tower's height, each step
  bool sticky_lift_flags = true;
  double failure_penalty = -10.0;
  int success_stacked_blocks = 3;  // StepInfo::success once this many are stacked
  double wall_y = 0.8;
  // K of the "nearby_blocks" view; 0 = no view; more than num_blocks means num_blocks.
  int nearby_blocks = 4;
  // The rasterised "local_view": a local_view_cells x local_view_cells occupancy window of
  // local_view_cell metre cells centred on the gripper base; 0 = no such part.
  int local_view_cells = 0;
  double local_view_cell = 0.04;
  // The "tower_top" part (after "local_view"): dy, dz from the gripper base to the top block
  // of the highest supported stack (ties: the one nearest the gripper), and that stack's
  // height in blocks (1 = a block on the table).
  bool tower_top = false;
  // The "time_left" part (last): (episode_length - steps taken) / episode_length.
  bool time_left = false;
  // The "reward_flags" part (before "time_left"): grasped, lift flag, above flag per block.
  bool reward_flags = false;
};

// Limits of the base position (servo targets are clipped to them): the fingertips stay
// 5 mm above the table and the plates inside the walls.
inline constexpr double kGripperMinZ = kFingerTipDepth + 0.005;
inline constexpr double kGripperMaxZ = 0.6;

// Options from a config; kInvalidArgument naming the field when the result is invalid.
StatusOr<BlockStackEnvOptions> BlockStackEnvOptionsFromConfig(
    const proto::BlockStackEnvConfig& config);

// Every field set explicitly from `options`.
proto::BlockStackEnvConfig BlockStackEnvConfigFromOptions(const BlockStackEnvOptions& options);

// Checks options without building an environment (the checks of BlockStackEnv::Create).
Status ValidateBlockStackEnvOptions(const BlockStackEnvOptions& options);

// "gripper_position" (3), "gripper_velocity" (3), "gripper_angle" (1), "finger_opening" (1),
// "blocks" (3 per block), and "nearby_blocks" (2 per viewed block, min(nearby_blocks,
// num_blocks) of them) when that view is on, "local_view" (local_view_cells^2) when on, and
// "tower_top" (3), "reward_flags" (3 per block) and "time_left" (1) when on.
ObsSpec BlockStackObservationSpec(const BlockStackEnvOptions& options);

// Gripper servo targets (y, z) and the finger command, in [-1, 1].
ActionSpec BlockStackActionSpec();

}  // namespace spirl::envs
