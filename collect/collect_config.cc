#include "collect/collect_config.h"

namespace spirl::collect {

StatusOr<MazeCollectOptions> CollectOptionsFromConfig(const proto::MazeCollectConfig& c) {
  MazeCollectOptions o;
  if (c.episodes() > 0) o.num_episodes = static_cast<int64_t>(c.episodes());
  o.seed = c.seed();
  if (c.workers() > 0) o.num_workers = static_cast<int>(c.workers());
  if (c.rows() > 0) o.maze.rows = static_cast<int>(c.rows());
  if (c.cols() > 0) o.maze.cols = static_cast<int>(c.cols());
  if (c.has_loop_probability()) o.maze.loop_probability = c.loop_probability();
  if (!c.style().empty()) {
    SPIRL_ASSIGN_OR_RETURN(o.maze.style, envs::ParseMazeStyle(c.style()));
  }
  if (c.episodes_per_layout() > 0)
    o.episodes_per_layout = static_cast<int>(c.episodes_per_layout());
  if (c.max_steps() > 0) o.max_steps = static_cast<int>(c.max_steps());
  if (c.min_steps() > 0) o.min_steps = static_cast<int>(c.min_steps());
  if (c.min_goal_distance() > 0) o.min_goal_distance = static_cast<int>(c.min_goal_distance());
  if (c.max_goal_distance() > 0) o.max_goal_distance = static_cast<int>(c.max_goal_distance());
  if (c.goal_tolerance() != 0.0) o.goal_tolerance = c.goal_tolerance();
  if (c.has_action_noise()) o.controller.action_noise = c.action_noise();
  if (c.waypoint_radius() != 0.0) o.controller.waypoint_radius = c.waypoint_radius();
  if (c.kp() != 0.0) o.controller.kp = c.kp();
  if (c.has_kd()) o.controller.kd = c.kd();
  if (c.num_wall_rays() > 0) o.env.num_wall_rays = static_cast<int>(c.num_wall_rays());
  if (c.wall_ray_range() != 0.0) o.env.wall_ray_range = c.wall_ray_range();
  if (c.local_map_radius() > 16) return InvalidArgumentError("local_map_radius must be at most 16");
  o.env.local_map_radius = static_cast<int>(c.local_map_radius());
  if (!(o.maze.loop_probability >= 0.0 && o.maze.loop_probability <= 1.0)) {
    return InvalidArgumentError("loop_probability must be in [0, 1]");
  }
  if (!(o.env.wall_ray_range > 0.0)) return InvalidArgumentError("wall_ray_range must be positive");
  SPIRL_RETURN_IF_ERROR(ValidateCollectOptions(o));
  return o;
}

std::string CollectOutput(const proto::MazeCollectConfig& config) {
  return config.out().empty() ? "data/maze.spirlds" : config.out();
}

proto::MazeCollectConfig CollectConfigFromOptions(const MazeCollectOptions& o,
                                                  const std::string& out) {
  proto::MazeCollectConfig c;
  c.set_out(out);
  c.set_episodes(static_cast<uint64_t>(o.num_episodes));
  c.set_seed(o.seed);
  c.set_workers(static_cast<uint32_t>(o.num_workers));
  c.set_rows(static_cast<uint32_t>(o.maze.rows));
  c.set_cols(static_cast<uint32_t>(o.maze.cols));
  c.set_loop_probability(o.maze.loop_probability);
  c.set_style(envs::MazeStyleName(o.maze.style));
  c.set_episodes_per_layout(static_cast<uint32_t>(o.episodes_per_layout));
  c.set_max_steps(static_cast<uint32_t>(o.max_steps));
  c.set_min_steps(static_cast<uint32_t>(o.min_steps));
  c.set_min_goal_distance(static_cast<uint32_t>(o.min_goal_distance));
  c.set_max_goal_distance(static_cast<uint32_t>(o.max_goal_distance));
  c.set_goal_tolerance(o.goal_tolerance);
  c.set_action_noise(o.controller.action_noise);
  c.set_waypoint_radius(o.controller.waypoint_radius);
  c.set_kp(o.controller.kp);
  c.set_kd(o.controller.kd);
  c.set_num_wall_rays(static_cast<uint32_t>(o.env.num_wall_rays));
  c.set_wall_ray_range(o.env.wall_ray_range);
  c.set_local_map_radius(static_cast<uint32_t>(o.env.local_map_radius));
  return c;
}

}  // namespace spirl::collect
