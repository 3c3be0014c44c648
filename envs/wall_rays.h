#pragma once
// The agent-centric local view of the maze: distances to the nearest wall along K rays in a
// ring around the ball, cast analytically on the layout grid (a grid traversal per ray, no
// MuJoCo ray casts), normalised to [0, 1] by the view range. Walls are exactly the boxes of
// the physics model, so this equals ideal rangefinders at the ball's centre.

#include <vector>

#include "env_spec/maze_layout.h"

namespace spirl::envs {

// Casts `num_rays` evenly spaced rays (ray 0 along +x, counter-clockwise) up to `range`.
class WallRayCaster {
 public:
  WallRayCaster(int num_rays, double range);

  int num_rays() const { return static_cast<int>(dx_.size()); }
  double range() const { return range_; }

  // Writes num_rays() values in [0, 1]: hit distance / range, 1 when nothing is within
  // range, 0 when (x, y) is inside a wall cell.
  void Cast(const MazeLayout& layout, double x, double y, float* out) const;

  // Distance along direction (dx, dy) (unit length) to the first wall, capped at `range`.
  static double CastOne(const MazeLayout& layout, double x, double y, double dx, double dy,
                        double range);

 private:
  double range_;
  std::vector<double> dx_;
  std::vector<double> dy_;
};

}  // namespace spirl::envs
