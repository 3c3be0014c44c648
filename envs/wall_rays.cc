#include "envs/wall_rays.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "common/status.h"

namespace spirl::envs {

WallRayCaster::WallRayCaster(int num_rays, double range) : range_(range) {
  SPIRL_CHECK(num_rays > 0 && range > 0.0, "wall rays need num_rays > 0 and range > 0");
  for (int k = 0; k < num_rays; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / num_rays;
    // Snap tiny components to zero so axis-aligned rays traverse exactly one axis.
    double c = std::cos(angle), s = std::sin(angle);
    if (std::abs(c) < 1e-12) c = 0.0;
    if (std::abs(s) < 1e-12) s = 0.0;
    dx_.push_back(c);
    dy_.push_back(s);
  }
}

double WallRayCaster::CastOne(const MazeLayout& layout, double x, double y, double dx, double dy,
                              double range) {
  int col = static_cast<int>(std::floor(x));
  int row = static_cast<int>(std::floor(y));
  if (layout.IsWall(row, col)) return 0.0;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const int step_col = dx > 0 ? 1 : -1;
  const int step_row = dy > 0 ? 1 : -1;
  const double delta_x = dx != 0.0 ? 1.0 / std::abs(dx) : kInf;
  const double delta_y = dy != 0.0 ? 1.0 / std::abs(dy) : kInf;
  double next_x = dx > 0 ? (col + 1 - x) * delta_x : dx < 0 ? (x - col) * delta_x : kInf;
  double next_y = dy > 0 ? (row + 1 - y) * delta_y : dy < 0 ? (y - row) * delta_y : kInf;
  while (true) {
    double t;
    if (next_x < next_y) {
      t = next_x;
      next_x += delta_x;
      col += step_col;
    } else {
      t = next_y;
      next_y += delta_y;
      row += step_row;
    }
    if (t >= range) return range;
    if (layout.IsWall(row, col)) return t;
  }
}

void WallRayCaster::Cast(const MazeLayout& layout, double x, double y, float* out) const {
  const double inv_range = 1.0 / range_;
  for (size_t k = 0; k < dx_.size(); ++k) {
    out[k] = static_cast<float>(CastOne(layout, x, y, dx_[k], dy_[k], range_) * inv_range);
  }
}

}  // namespace spirl::envs
