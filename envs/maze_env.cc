#include "envs/maze_env.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>

#include "envs/seeding.h"

namespace spirl::envs {
namespace {

double Gaussian(std::mt19937_64& rng) {
  // Box-Muller with platform-independent uniforms (std::normal_distribution is not).
  const double u1 = 1.0 - UniformUnit(rng);  // (0, 1]
  const double u2 = UniformUnit(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

// The row (of y) or column (of x) of the grid cell holding a coordinate.
int CellOf(double coordinate) { return static_cast<int>(std::floor(coordinate)); }

Status ValidateOptions(const MazeEnvOptions& o) {
  if (o.episode_length <= 0) return InvalidArgumentError("maze episode_length must be positive");
  if (!(o.goal_radius > 0.0)) return InvalidArgumentError("maze goal_radius must be positive");
  if (o.num_wall_rays <= 0) return InvalidArgumentError("maze num_wall_rays must be positive");
  if (!(o.wall_ray_range > 0.0))
    return InvalidArgumentError("maze wall_ray_range must be positive");
  if (!(o.reset_position_noise >= 0.0 && o.reset_position_noise < 0.5) ||
      !(o.reset_velocity_noise >= 0.0)) {
    return InvalidArgumentError("maze reset noise must be >= 0 (position noise < 0.5)");
  }
  return OkStatus();
}

}  // namespace

SharedMjModel MazeEnv::LocalWallModel() {
  static SharedMjModel model = [] {
    auto compiled = CompileMjcf(BuildLocalWallMazeMjcf());
    SPIRL_CHECK(compiled.ok(), compiled.status().ToString());
    return *compiled;
  }();
  return model;
}

StatusOr<std::unique_ptr<MazeEnv>> MazeEnv::Create(std::shared_ptr<const MazeLayout> layout,
                                                   const MazeEnvOptions& options,
                                                   SharedMjModel model) {
  SPIRL_CHECK(layout != nullptr, "MazeEnv needs a layout");
  SPIRL_RETURN_IF_ERROR(ValidateOptions(options));
  if (options.random_start_goal) {
    if (layout->CountFree() < 2)
      return InvalidArgumentError("maze layout needs two free cells for random start/goal");
  } else if (!layout->start() || !layout->goal()) {
    return InvalidArgumentError("maze layout '" + layout->name() +
                                "' has no start 'S' and goal 'G'");
  }
  if (model == nullptr) {
    if (options.physics == WallPhysics::kLocal) {
      model = LocalWallModel();
    } else {
      SPIRL_ASSIGN_OR_RETURN(model, CompileMjcf(BuildFullMazeMjcf(*layout)));
    }
  }
  if (options.physics == WallPhysics::kLocal && model->nmocap != kLocalWallSlots) {
    return InvalidArgumentError(
        "local-wall maze physics needs the model of BuildLocalWallMazeMjcf");
  }
  return std::unique_ptr<MazeEnv>(new MazeEnv(std::move(layout), options, std::move(model)));
}

MazeEnv::MazeEnv(std::shared_ptr<const MazeLayout> layout, const MazeEnvOptions& options,
                 SharedMjModel model)
    : layout_(std::move(layout)),
      options_(options),
      model_(std::move(model)),
      data_(MakeMjData(model_.get())),
      rays_(options.num_wall_rays, options.wall_ray_range) {
  const int joint_x = mj_name2id(model_.get(), mjOBJ_JOINT, kBallJointX);
  const int joint_y = mj_name2id(model_.get(), mjOBJ_JOINT, kBallJointY);
  SPIRL_CHECK(joint_x >= 0 && joint_y >= 0 && model_->nu == 2, "not a point-maze model");
  qpos_x_ = model_->jnt_qposadr[joint_x];
  qpos_y_ = model_->jnt_qposadr[joint_y];
  qvel_x_ = model_->jnt_dofadr[joint_x];
  qvel_y_ = model_->jnt_dofadr[joint_y];
  obs_spec_ = MazeObservationSpec(options_);
  walls_offset_ = obs_spec_.Find("walls")->offset;
  goal_offset_ = obs_spec_.Find("goal")->offset;
  if (const ObsPart* map = obs_spec_.Find("local_map")) local_map_offset_ = map->offset;
  action_spec_ = MazeActionSpec();
  if (layout_->start()) start_ = *layout_->start();
  if (layout_->goal()) goal_ = *layout_->goal();
  if (!layout_->start() || !layout_->goal()) {
    const std::vector<GridCell> free = layout_->FreeCells();
    start_ = free.front();
    goal_ = free.back();
  }
}

void MazeEnv::SetStartGoal(GridCell start, GridCell goal) {
  SPIRL_CHECK(!layout_->IsWall(start) && !layout_->IsWall(goal),
              "start and goal must be free cells");
  start_ = start;
  goal_ = goal;
}

void MazeEnv::Reset(uint64_t seed, std::span<float> obs) {
  rng_.seed(seed);
  if (options_.random_start_goal) {
    const std::vector<GridCell> free = layout_->FreeCells();
    const int s = UniformIndex(rng_, static_cast<int>(free.size()));
    int g = UniformIndex(rng_, static_cast<int>(free.size()) - 1);
    if (g >= s) ++g;
    start_ = free[s];
    goal_ = free[g];
  }
  mj_resetData(model_.get(), data_.get());
  const double noise = options_.reset_position_noise;
  data_->qpos[qpos_x_] = start_.col + 0.5 + noise * (2.0 * UniformUnit(rng_) - 1.0);
  data_->qpos[qpos_y_] = start_.row + 0.5 + noise * (2.0 * UniformUnit(rng_) - 1.0);
  data_->qvel[qvel_x_] = options_.reset_velocity_noise * Gaussian(rng_);
  data_->qvel[qvel_y_] = options_.reset_velocity_noise * Gaussian(rng_);
  step_ = 0;
  success_ = false;
  PlaceLocalWalls(/*force=*/true);
  WriteObservation(obs);
}

StepResult MazeEnv::Step(std::span<const float> action, std::span<float> obs) {
  SPIRL_CHECK(step_ < options_.episode_length, "MazeEnv::Step after the episode ended");
  SPIRL_CHECK(action.size() >= 2, "maze action needs 2 values");
  for (int i = 0; i < 2; ++i) {
    const float a = action[i];
    data_->ctrl[i] = std::isfinite(a) ? std::clamp(a, -1.0f, 1.0f) : 0.0f;
  }
  PlaceLocalWalls(/*force=*/false);
  const double x0 = x(), y0 = y();
  mj_step(model_.get(), data_.get());
  UndoWallBreach(x0, y0);
  ++step_;
  StepResult result;
  result.info.at_goal = AtGoal();
  success_ = success_ || result.info.at_goal;
  result.reward = result.info.at_goal ? 1.0f : 0.0f;
  result.done = step_ >= options_.episode_length;
  result.info.truncated = result.done;
  result.info.success = success_;
  result.info.step = step_;
  WriteObservation(obs);
  return result;
}

void MazeEnv::UndoWallBreach(double x0, double y0) {
  if (!layout_->IsWall(CellOf(y()), CellOf(x()))) return;
  ++wall_breaches_;
  const int row0 = CellOf(y0), col0 = CellOf(x0);
  double& qx = data_->qpos[qpos_x_];
  double& qy = data_->qpos[qpos_y_];
  // x first, along the starting row; then y, in the column that leaves. Moves are under one
  // cell per step (terminal speed), so a crossed face is one of the starting cell's.
  if (layout_->IsWall(row0, CellOf(qx))) {
    qx = CellOf(qx) > col0 ? col0 + 1 - kMazeBallRadius : col0 + kMazeBallRadius;
    data_->qvel[qvel_x_] = 0.0;
  }
  if (layout_->IsWall(CellOf(qy), CellOf(qx))) {
    qy = CellOf(qy) > row0 ? row0 + 1 - kMazeBallRadius : row0 + kMazeBallRadius;
    data_->qvel[qvel_y_] = 0.0;
  }
  mj_forward(model_.get(), data_.get());
}

void MazeEnv::PlaceLocalWalls(bool force) {
  if (options_.physics != WallPhysics::kLocal) return;
  const GridCell cell{CellOf(y()), CellOf(x())};
  if (!force && cell == wall_cell_) return;
  wall_cell_ = cell;
  int slot = 0;
  for (int dr = -1; dr <= 1; ++dr) {
    for (int dc = -1; dc <= 1; ++dc) {
      const int r = cell.row + dr, c = cell.col + dc;
      if (!layout_->IsWall(r, c)) continue;
      double* xyz = data_->mocap_pos + 3 * slot;
      xyz[0] = c + 0.5;
      xyz[1] = r + 0.5;
      xyz[2] = 0.0;
      ++slot;
    }
  }
  for (; slot < kLocalWallSlots; ++slot) ParkedSlotPosition(slot, data_->mocap_pos + 3 * slot);
}

void MazeEnv::WriteObservation(std::span<float> obs) const {
  SPIRL_CHECK(obs.size() >= static_cast<size_t>(obs_spec_.dim),
              "maze observation buffer too small");
  float* out = obs.data();
  out[0] = static_cast<float>(x());
  out[1] = static_cast<float>(y());
  out[2] = static_cast<float>(vx());
  out[3] = static_cast<float>(vy());
  rays_.Cast(*layout_, x(), y(), out + walls_offset_);
  out[goal_offset_] = static_cast<float>(goal_.col + 0.5);
  out[goal_offset_ + 1] = static_cast<float>(goal_.row + 0.5);
  if (local_map_offset_ >= 0) {
    const int r = options_.local_map_radius;
    const int row = CellOf(y()), col = CellOf(x());
    float* map = out + local_map_offset_;
    for (int dr = -r; dr <= r; ++dr) {
      for (int dc = -r; dc <= r; ++dc) *map++ = layout_->IsWall(row + dr, col + dc) ? 1.0f : 0.0f;
    }
  }
}

double MazeEnv::GoalDistance() const {
  return std::hypot(x() - (goal_.col + 0.5), y() - (goal_.row + 0.5));
}

}  // namespace spirl::envs
