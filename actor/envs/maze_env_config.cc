#include "actor/envs/maze_env_config.h"

#include "actor/envs/builtin_layouts.h"

namespace spirl::actor {

StatusOr<MazeEnvOptions> MazeEnvOptionsFromConfig(const proto::MazeEnvConfig& c) {
  MazeEnvOptions o;
  if (c.episode_length() > 0) o.episode_length = static_cast<int>(c.episode_length());
  if (c.goal_radius() != 0.0) o.goal_radius = c.goal_radius();
  if (c.num_wall_rays() > 0) o.num_wall_rays = static_cast<int>(c.num_wall_rays());
  if (c.wall_ray_range() != 0.0) o.wall_ray_range = c.wall_ray_range();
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

StatusOr<std::unique_ptr<MazeEnv>> MakeMazeEnv(const proto::MazeEnvConfig& config) {
  SPIRL_ASSIGN_OR_RETURN(MazeEnvOptions options, MazeEnvOptionsFromConfig(config));
  SPIRL_ASSIGN_OR_RETURN(MazeLayout layout,
                         ResolveLayout(config.layout().empty() ? "target40" : config.layout()));
  return MazeEnv::Create(std::make_shared<const MazeLayout>(std::move(layout)), options);
}

StatusOr<std::unique_ptr<EnvBatch>> MakeMazeEnvBatch(const proto::MazeEnvConfig& config,
                                                     int num_envs) {
  if (num_envs < 1) return InvalidArgumentError("a maze env batch needs at least one environment");
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<MazeEnv> first, MakeMazeEnv(config));
  // The rest share the first one's layout and compiled model.
  std::shared_ptr<const MazeLayout> layout = first->shared_layout();
  SharedMjModel model = first->shared_model();
  const MazeEnvOptions options = first->options();
  std::vector<std::unique_ptr<Env>> envs;
  envs.push_back(std::move(first));
  for (int i = 1; i < num_envs; ++i) {
    SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<MazeEnv> env, MazeEnv::Create(layout, options, model));
    envs.push_back(std::move(env));
  }
  return std::make_unique<EnvBatch>(std::move(envs));
}

}  // namespace spirl::actor
