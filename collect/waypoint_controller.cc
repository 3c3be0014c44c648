#include "collect/waypoint_controller.h"

#include <algorithm>
#include <cmath>

#include "envs/seeding.h"

namespace spirl::collect {
namespace {

constexpr int kDr[4] = {-1, 1, 0, 0};
constexpr int kDc[4] = {0, 0, -1, 1};

double StandardNormal(std::mt19937_64& rng) {
  const double u1 = 1.0 - envs::UniformUnit(rng);
  const double u2 = envs::UniformUnit(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace

WaypointController::WaypointController(const envs::MazeLayout& layout, envs::GridCell goal,
                                       const WaypointControllerOptions& options)
    : layout_(layout), goal_(goal), options_(options), to_goal_(layout, goal) {}

void WaypointController::Replan(envs::GridCell from) {
  path_.clear();
  next_ = 0;
  int d = to_goal_.At(from);
  if (d == envs::GridDistances::kUnreachable) return;
  envs::GridCell cell = from;
  path_.push_back(cell);
  while (d > 0) {
    for (int k = 0; k < 4; ++k) {
      const envs::GridCell n{cell.row + kDr[k], cell.col + kDc[k]};
      if (to_goal_.At(n) == d - 1) {
        cell = n;
        break;
      }
    }
    --d;
    path_.push_back(cell);
  }
  next_ = path_.size() > 1 ? 1 : 0;
}

void WaypointController::Act(double x, double y, double vx, double vy, std::mt19937_64& rng,
                             float* action) {
  const envs::GridCell cell{static_cast<int>(std::floor(y)), static_cast<int>(std::floor(x))};
  // On path: the ball is in the cell it left (next_ - 1) or the one it approaches (next_).
  const bool on_path =
      !path_.empty() && (path_[next_] == cell || (next_ > 0 && path_[next_ - 1] == cell));
  if (!on_path && !layout_.IsWall(cell)) Replan(cell);
  if (!path_.empty()) {
    auto centre_distance = [&](size_t i) {
      return std::hypot(x - (path_[i].col + 0.5), y - (path_[i].row + 0.5));
    };
    while (next_ + 1 < path_.size() && centre_distance(next_) < options_.waypoint_radius) ++next_;
    target_x_ = path_[next_].col + 0.5;
    target_y_ = path_[next_].row + 0.5;
  }
  const double ax = options_.kp * (target_x_ - x) + options_.kd * vx;
  const double ay = options_.kp * (target_y_ - y) + options_.kd * vy;
  const double noise = options_.action_noise;
  action[0] = static_cast<float>(std::clamp(ax + noise * StandardNormal(rng), -1.0, 1.0));
  action[1] = static_cast<float>(std::clamp(ay + noise * StandardNormal(rng), -1.0, 1.0));
}

}  // namespace spirl::collect
