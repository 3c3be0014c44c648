#include "collect/block_stack/block_stack_collect_config.h"

#include <algorithm>

namespace spirl::collect {

StatusOr<BlockStackCollectOptions> BlockStackCollectOptionsFromConfig(
    const proto::BlockStackCollectConfig& c) {
  BlockStackCollectOptions o;
  if (c.episodes() > 0) o.num_episodes = static_cast<int64_t>(c.episodes());
  o.seed = c.seed();
  if (c.workers() > 0) o.num_workers = static_cast<int>(c.workers());
  if (c.num_blocks() > 0) o.env.num_blocks = static_cast<int>(c.num_blocks());
  if (c.max_steps() > 0) o.max_steps = static_cast<int>(c.max_steps());
  if (c.min_tower_height() > 0) o.min_tower_height = static_cast<int>(c.min_tower_height());
  if (c.max_tower_height() > 0) o.max_tower_height = static_cast<int>(c.max_tower_height());
  if (c.has_action_noise()) o.policy.action_noise = c.action_noise();
  if (c.has_via_point_offset()) o.policy.via_point_offset = c.via_point_offset();
  if (c.frame_skip() > 0) o.env.frame_skip = static_cast<int>(c.frame_skip());
  if (c.action_scale() != 0.0) o.env.action_scale = c.action_scale();
  if (c.placement_half_width() != 0.0) o.env.placement_half_width = c.placement_half_width();
  if (c.min_block_gap() != 0.0) o.env.min_block_gap = c.min_block_gap();
  if (c.has_nearby_blocks()) o.env.nearby_blocks = static_cast<int>(c.nearby_blocks());
  o.env.local_view_cells = static_cast<int>(c.local_view_cells());
  if (c.local_view_cell() != 0.0) o.env.local_view_cell = c.local_view_cell();
  o.env.tower_top = c.tower_top();
  o.record_clean_actions = c.record_clean_actions();
  o.nearest_first = c.nearest_first();
  if (c.has_nearest_tie_margin()) o.nearest_tie_margin = c.nearest_tie_margin();
  o.placements = static_cast<int>(std::min<uint32_t>(c.placements(), 64));
  o.prestacked_min = static_cast<int>(std::min<uint32_t>(c.prestacked_min(), 64));
  if (c.has_prestacked_max())
    o.prestacked_max = static_cast<int>(std::min<uint32_t>(c.prestacked_max(), 64));
  SPIRL_RETURN_IF_ERROR(ValidateBlockStackCollectOptions(o));
  return o;
}

std::string BlockStackCollectOutput(const proto::BlockStackCollectConfig& config) {
  return config.out().empty() ? "data/block_stack.spirlds" : config.out();
}

proto::BlockStackCollectConfig BlockStackCollectConfigFromOptions(const BlockStackCollectOptions& o,
                                                                  const std::string& out) {
  proto::BlockStackCollectConfig c;
  c.set_out(out);
  c.set_episodes(static_cast<uint64_t>(o.num_episodes));
  c.set_seed(o.seed);
  c.set_workers(static_cast<uint32_t>(o.num_workers));
  c.set_num_blocks(static_cast<uint32_t>(o.env.num_blocks));
  c.set_max_steps(static_cast<uint32_t>(o.max_steps));
  c.set_min_tower_height(static_cast<uint32_t>(o.min_tower_height));
  c.set_max_tower_height(static_cast<uint32_t>(o.max_tower_height));
  c.set_action_noise(o.policy.action_noise);
  if (o.policy.via_point_offset > 0.0) c.set_via_point_offset(o.policy.via_point_offset);
  c.set_frame_skip(static_cast<uint32_t>(o.env.frame_skip));
  c.set_action_scale(o.env.action_scale);
  c.set_placement_half_width(o.env.placement_half_width);
  c.set_min_block_gap(o.env.min_block_gap);
  c.set_nearby_blocks(static_cast<uint32_t>(o.env.nearby_blocks));
  c.set_local_view_cells(static_cast<uint32_t>(o.env.local_view_cells));
  c.set_local_view_cell(o.env.local_view_cell);
  c.set_tower_top(o.env.tower_top);
  c.set_record_clean_actions(o.record_clean_actions);
  if (o.nearest_first) c.set_nearest_first(true);
  if (o.nearest_tie_margin > 0.0) c.set_nearest_tie_margin(o.nearest_tie_margin);
  c.set_placements(static_cast<uint32_t>(o.placements));
  c.set_prestacked_min(static_cast<uint32_t>(o.prestacked_min));
  c.set_prestacked_max(static_cast<uint32_t>(o.prestacked_max));
  return c;
}

}  // namespace spirl::collect
