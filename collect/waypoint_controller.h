#pragma once
// The scripted expert of the maze dataset, as in D4RL maze2d: a planner over grid cells
// (BFS distances to the goal) gives waypoints at cell centres, and a PD controller follows
// them: action = clip(kp * (waypoint - position) + kd * velocity + noise, -1, 1).

#include <random>
#include <vector>

#include "env_spec/maze_layout.h"
#include "envs/grid_distance.h"

namespace spirl::collect {

// Gains and noise of the waypoint follower; kp 10 and kd -1 are D4RL's.
struct WaypointControllerOptions {
  double kp = 10.0;
  double kd = -1.0;
  // The next waypoint is taken once the ball is this close to the current one.
  double waypoint_radius = 0.5;
  // Standard deviation of the Gaussian noise added to the PD action before clipping.
  double action_noise = 0.1;
};

// Follows the shortest path from the ball's cell to one goal cell. Replans from the
// current cell whenever the ball leaves the planned path. Not thread-safe.
class WaypointController {
 public:
  // `goal` must be a free cell of `layout` (checked); the layout must outlive the controller.
  WaypointController(const envs::MazeLayout& layout, envs::GridCell goal,
                     const WaypointControllerOptions& options);

  // Steps on the shortest path from `from` to the goal; kUnreachable when there is none.
  int DistanceToGoal(envs::GridCell from) const { return to_goal_.At(from); }

  // Writes the 2-D action for a ball at (x, y) with velocity (vx, vy). `rng` draws the noise.
  void Act(double x, double y, double vx, double vy, std::mt19937_64& rng, float* action);

  // The waypoint the last Act steered to (cell centre, world coordinates).
  double target_x() const { return target_x_; }
  double target_y() const { return target_y_; }

 private:
  void Replan(envs::GridCell from);

  const envs::MazeLayout& layout_;
  envs::GridCell goal_;
  WaypointControllerOptions options_;
  envs::GridDistances to_goal_;
  std::vector<envs::GridCell> path_;  // cells from the planning cell to the goal
  size_t next_ = 0;                   // index in path_ of the waypoint being approached
  double target_x_ = 0.0, target_y_ = 0.0;
};

}  // namespace spirl::collect
