#pragma once
// MazeEnvConfig (proto/maze.proto) -> MazeEnvOptions, and what an agent sees of the maze
// (observation and action specs), computed without building an environment: the one place
// that applies the config's defaults and checks its values.

#include "common/obs/obs_spec.h"
#include "common/status.h"
#include "env_spec/action_spec.h"
#include "env_spec/maze_mjcf.h"
#include "proto/maze.pb.h"

namespace spirl::envs {

// Episode, reward and observation settings; defaults follow the SPiRL maze task.
struct MazeEnvOptions {
  int episode_length = 2000;
  double goal_radius = 1.0;  // paper-era SPiRL; later versions use 2.0
  int num_wall_rays = 16;
  double wall_ray_range = 3.0;  // cells; rays report min(distance, range) / range
  // "local_map": the (2r + 1)^2 cells around the agent's, 1 = wall; 0 = no such part.
  int local_map_radius = 0;
  WallPhysics physics = WallPhysics::kLocal;
  // Reset noise as in D4RL: position +- uniform, velocity ~ N(0, sigma^2).
  double reset_position_noise = 0.1;
  double reset_velocity_noise = 0.1;
  // Draw a fresh start and goal cell (distinct, free) from the reset seed every episode,
  // ignoring the layout's S and G.
  bool random_start_goal = false;
};

// Options with defaults filled in for zero/unset fields; kInvalidArgument naming the field.
StatusOr<MazeEnvOptions> MazeEnvOptionsFromConfig(const proto::MazeEnvConfig& config);

// "position" (2), "velocity" (2), "walls" (num_wall_rays), "goal" (2), then "local_map"
// ((2 local_map_radius + 1)^2) when local_map_radius > 0.
ObsSpec MazeObservationSpec(const MazeEnvOptions& options);

// 2-D force on the point mass, in [-1, 1].
ActionSpec MazeActionSpec();

}  // namespace spirl::envs
