#include "env_spec/block_stack/block_stack_env_config.h"

#include <algorithm>
#include <cmath>

namespace spirl::envs {

Status ValidateBlockStackEnvOptions(const BlockStackEnvOptions& o) {
  if (o.num_blocks < 1 || o.num_blocks > 64)
    return InvalidArgumentError("block_stack num_blocks must be in [1, 64]");
  if (o.episode_length <= 0)
    return InvalidArgumentError("block_stack episode_length must be positive");
  if (o.frame_skip < 1 || o.frame_skip > 1000)
    return InvalidArgumentError("block_stack frame_skip must be in [1, 1000]");
  if (!(o.action_scale > 0.0 && o.action_scale <= 0.2))
    return InvalidArgumentError("block_stack action_scale must be in (0, 0.2] m");
  if (!(o.wall_y > 0.2)) return InvalidArgumentError("block_stack wall_y must exceed 0.2 m");
  if (!(o.placement_half_width > 0.0 && o.placement_half_width + 0.025 < o.wall_y))
    return InvalidArgumentError("block_stack placement_half_width must be in (0, wall_y - 0.025)");
  if (o.placement == BlockPlacement::kRow &&
      !(o.row_spacing >= 0.05 && (o.num_blocks - 1) * o.row_spacing / 2 + 0.025 < o.wall_y)) {
    return InvalidArgumentError(
        "block_stack row_spacing must be >= 0.05 m and the row must fit between the walls");
  }
  if (o.placement == BlockPlacement::kRandom &&
      !(o.min_block_gap >= 0.05 &&
        (o.num_blocks - 1) * o.min_block_gap <= 2 * o.placement_half_width)) {
    return InvalidArgumentError(
        "block_stack min_block_gap must be >= 0.05 m and num_blocks must fit into the "
        "placement range");
  }
  if (!(o.gripper_start_z >= kGripperMinZ && o.gripper_start_z <= kGripperMaxZ))
    return InvalidArgumentError("block_stack gripper_start_z must be within the gripper's range");
  if (!(std::abs(o.gripper_start_y) < o.wall_y - 0.07))
    return InvalidArgumentError("block_stack gripper_start_y must lie between the walls");
  if (o.nearby_blocks < 0 || o.nearby_blocks > 64)
    return InvalidArgumentError("block_stack nearby_blocks must be in [0, 64]");
  if (o.local_view_cells < 0 || o.local_view_cells > 64)
    return InvalidArgumentError("block_stack local_view_cells must be in [0, 64]");
  if (!(o.local_view_cell >= 0.005 && o.local_view_cell <= 0.2))
    return InvalidArgumentError("block_stack local_view_cell must be in [0.005, 0.2] m");
  if (!std::isfinite(o.failure_penalty))
    return InvalidArgumentError("block_stack failure_penalty must be finite");
  if (o.grasp_steps < 1 || o.grasp_steps > 1000)
    return InvalidArgumentError("block_stack grasp_steps must be in [1, 1000]");
  if (!(std::isfinite(o.level_reward) && o.level_reward >= 0))
    return InvalidArgumentError("block_stack level_reward must be finite and >= 0");
  return OkStatus();
}

StatusOr<BlockStackEnvOptions> BlockStackEnvOptionsFromConfig(const proto::BlockStackEnvConfig& c) {
  BlockStackEnvOptions o;
  if (c.num_blocks() > 0) o.num_blocks = static_cast<int>(c.num_blocks());
  if (c.episode_length() > 0) o.episode_length = static_cast<int>(c.episode_length());
  if (c.frame_skip() > 0) o.frame_skip = static_cast<int>(c.frame_skip());
  if (c.action_scale() != 0.0) o.action_scale = c.action_scale();
  if (c.placement() == proto::BLOCK_PLACEMENT_RANDOM) o.placement = BlockPlacement::kRandom;
  if (c.row_spacing() != 0.0) o.row_spacing = c.row_spacing();
  if (c.placement_half_width() != 0.0) o.placement_half_width = c.placement_half_width();
  if (c.min_block_gap() != 0.0) o.min_block_gap = c.min_block_gap();
  if (c.has_gripper_start_y()) o.gripper_start_y = c.gripper_start_y();
  if (c.gripper_start_z() != 0.0) o.gripper_start_z = c.gripper_start_z();
  o.random_gripper_start = c.random_gripper_start();
  if (c.has_require_grasp()) o.require_grasp = c.require_grasp();
  if (c.has_sticky_lift_flags()) o.sticky_lift_flags = c.sticky_lift_flags();
  if (c.has_failure_penalty()) o.failure_penalty = c.failure_penalty();
  if (c.success_stacked_blocks() > 0)
    o.success_stacked_blocks = static_cast<int>(c.success_stacked_blocks());
  if (c.has_nearby_blocks()) o.nearby_blocks = static_cast<int>(c.nearby_blocks());
  o.local_view_cells = static_cast<int>(c.local_view_cells());
  if (c.local_view_cell() != 0.0) o.local_view_cell = c.local_view_cell();
  if (c.grasp_steps() > 0) o.grasp_steps = static_cast<int>(c.grasp_steps());
  if (c.level_reward() != 0.0) o.level_reward = c.level_reward();
  o.tower_top = c.tower_top();
  o.time_left = c.time_left();
  o.reward_flags = c.reward_flags();
  SPIRL_RETURN_IF_ERROR(ValidateBlockStackEnvOptions(o));
  return o;
}

proto::BlockStackEnvConfig BlockStackEnvConfigFromOptions(const BlockStackEnvOptions& o) {
  proto::BlockStackEnvConfig c;
  c.set_num_blocks(static_cast<uint32_t>(o.num_blocks));
  c.set_episode_length(static_cast<uint32_t>(o.episode_length));
  c.set_frame_skip(static_cast<uint32_t>(o.frame_skip));
  c.set_action_scale(o.action_scale);
  c.set_placement(o.placement == BlockPlacement::kRandom ? proto::BLOCK_PLACEMENT_RANDOM
                                                         : proto::BLOCK_PLACEMENT_ROW);
  c.set_row_spacing(o.row_spacing);
  c.set_placement_half_width(o.placement_half_width);
  c.set_min_block_gap(o.min_block_gap);
  c.set_gripper_start_y(o.gripper_start_y);
  c.set_gripper_start_z(o.gripper_start_z);
  c.set_random_gripper_start(o.random_gripper_start);
  c.set_require_grasp(o.require_grasp);
  c.set_sticky_lift_flags(o.sticky_lift_flags);
  c.set_failure_penalty(o.failure_penalty);
  c.set_success_stacked_blocks(static_cast<uint32_t>(o.success_stacked_blocks));
  c.set_nearby_blocks(static_cast<uint32_t>(o.nearby_blocks));
  c.set_local_view_cells(static_cast<uint32_t>(o.local_view_cells));
  c.set_local_view_cell(o.local_view_cell);
  c.set_grasp_steps(static_cast<uint32_t>(o.grasp_steps));
  c.set_level_reward(o.level_reward);
  c.set_tower_top(o.tower_top);
  c.set_time_left(o.time_left);
  c.set_reward_flags(o.reward_flags);
  return c;
}

ObsSpec BlockStackObservationSpec(const BlockStackEnvOptions& options) {
  ObsSpec spec;
  spec.Add("gripper_position", 3);
  spec.Add("gripper_velocity", 3);
  spec.Add("gripper_angle", 1);
  spec.Add("finger_opening", 1);
  spec.Add("blocks", 3 * options.num_blocks);
  const int nearby = std::min(options.nearby_blocks, options.num_blocks);
  if (nearby > 0) spec.Add("nearby_blocks", 2 * nearby);
  if (options.local_view_cells > 0)
    spec.Add("local_view", options.local_view_cells * options.local_view_cells);
  if (options.tower_top) spec.Add("tower_top", 3);
  if (options.reward_flags) spec.Add("reward_flags", 3 * options.num_blocks);
  if (options.time_left) spec.Add("time_left", 1);
  return spec;
}

ActionSpec BlockStackActionSpec() { return {3, -1.0f, 1.0f}; }

}  // namespace spirl::envs
