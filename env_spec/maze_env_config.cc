#include "env_spec/maze_env_config.h"

#include <algorithm>
#include <string>

namespace spirl::envs {

StatusOr<MazeEnvOptions> MazeEnvOptionsFromConfig(const proto::MazeEnvConfig& c) {
  MazeEnvOptions o;
  if (c.episode_length() > 0) o.episode_length = static_cast<int>(c.episode_length());
  if (c.goal_radius() != 0.0) o.goal_radius = c.goal_radius();
  if (c.num_wall_rays() > 0) o.num_wall_rays = static_cast<int>(c.num_wall_rays());
  if (c.wall_ray_range() != 0.0) o.wall_ray_range = c.wall_ray_range();
  o.local_map_radius = static_cast<int>(std::min<uint32_t>(c.local_map_radius(), 1000));
  if (o.local_map_radius > 16)
    return InvalidArgumentError("maze local_map_radius must be at most 16 (a 33 x 33 grid)");
  switch (c.physics()) {
    case proto::MAZE_WALL_PHYSICS_DEFAULT:
    case proto::MAZE_WALL_PHYSICS_LOCAL:
      o.physics = WallPhysics::kLocal;
      break;
    case proto::MAZE_WALL_PHYSICS_FULL:
      o.physics = WallPhysics::kFull;
      break;
    default:
      return InvalidArgumentError("maze physics: unknown value " + std::to_string(c.physics()));
  }
  o.random_start_goal = c.random_start_goal();
  if (c.has_reset_position_noise()) o.reset_position_noise = c.reset_position_noise();
  if (c.has_reset_velocity_noise()) o.reset_velocity_noise = c.reset_velocity_noise();
  if (!(o.goal_radius > 0.0)) return InvalidArgumentError("maze goal_radius must be positive");
  if (!(o.wall_ray_range > 0.0))
    return InvalidArgumentError("maze wall_ray_range must be positive");
  if (!(o.reset_position_noise >= 0.0 && o.reset_position_noise < 0.5)) {
    return InvalidArgumentError("maze reset_position_noise must be in [0, 0.5)");
  }
  if (!(o.reset_velocity_noise >= 0.0))
    return InvalidArgumentError("maze reset_velocity_noise must be >= 0");
  return o;
}

ObsSpec MazeObservationSpec(const MazeEnvOptions& options) {
  ObsSpec spec;
  spec.Add("position", 2);
  spec.Add("velocity", 2);
  spec.Add("walls", options.num_wall_rays);
  spec.Add("goal", 2);
  if (options.local_map_radius > 0) {
    const int side = 2 * options.local_map_radius + 1;
    spec.Add("local_map", side * side);
  }
  return spec;
}

ActionSpec MazeActionSpec() { return {2, -1.0f, 1.0f}; }

}  // namespace spirl::envs
