#pragma once
// The point-mass maze environment (D4RL maze2d physics). Observation parts, float32:
// "position" (x, y), "velocity" (vx, vy), "walls" (the local wall view, WallRayCaster) and
// "goal" (goal centre x, y). Reward 1 for every step that ends within goal_radius of the
// goal centre; episodes last episode_length steps with no early termination; `success`
// is sticky once the goal radius has been reached.
// Walls hold: MuJoCo resolves a contact along the box face nearest the ball's centre, so a
// ball that slides fast along one wall into another (> ~0.2 cells per step) can end a step
// with its centre inside the second wall and be pushed sideways instead of stopped, then fly
// on through it (a trained policy used this to leave rooms:42x42:306). After every physics
// step a centre that entered a wall cell is put back against the face it crossed, with its
// velocity through that face zeroed (an inelastic stop, what contact gives at lower speed).
// Real contact never lets the centre in (that needs a penetration of a whole radius), so
// this changes nothing else; wall_breaches() counts the steps it acted on.

#include <cstdint>
#include <memory>
#include <optional>
#include <random>

#include "common/status.h"
#include "env_spec/maze_env_config.h"
#include "env_spec/maze_layout.h"
#include "env_spec/maze_mjcf.h"
#include "envs/env.h"
#include "envs/mujoco_handles.h"
#include "envs/wall_rays.h"

namespace spirl::envs {

// One point-mass maze. Owns its mjData; shares the (read-only) compiled model.
class MazeEnv : public Env {
 public:
  // kInvalidArgument for bad options, or a layout without start/goal when
  // random_start_goal is off. `model` may be passed to share it between environments (it
  // must come from BuildLocalWallMazeMjcf for kLocal, or this layout's full MJCF for kFull);
  // when null, kLocal uses one process-wide model and kFull compiles the layout.
  static StatusOr<std::unique_ptr<MazeEnv>> Create(std::shared_ptr<const MazeLayout> layout,
                                                   const MazeEnvOptions& options,
                                                   SharedMjModel model = nullptr);

  // The process-wide layout-independent model of WallPhysics::kLocal (compiled once).
  static SharedMjModel LocalWallModel();

  const ObsSpec& observation_spec() const override { return obs_spec_; }
  const ActionSpec& action_spec() const override { return action_spec_; }
  void Reset(uint64_t seed, std::span<float> obs) override;
  StepResult Step(std::span<const float> action, std::span<float> obs) override;

  // Fixes start and goal for the following resets (both free cells; checked).
  void SetStartGoal(GridCell start, GridCell goal);

  const MazeLayout& layout() const { return *layout_; }
  const MazeEnvOptions& options() const { return options_; }
  GridCell start_cell() const { return start_; }
  GridCell goal_cell() const { return goal_; }
  double x() const { return data_->qpos[qpos_x_]; }
  double y() const { return data_->qpos[qpos_y_]; }
  double vx() const { return data_->qvel[qvel_x_]; }
  double vy() const { return data_->qvel[qvel_y_]; }
  int step_count() const { return step_; }
  // Steps (since construction) whose physics put the ball's centre inside a wall cell, undone.
  int64_t wall_breaches() const { return wall_breaches_; }
  // The ball is within goal_radius of the goal centre (what rewards a step).
  bool AtGoal() const { return GoalDistance() <= options_.goal_radius; }
  bool done() const { return step_ >= options_.episode_length; }
  const mjModel* model() const { return model_.get(); }
  // The compiled model, to share with further environments on the same layout.
  const SharedMjModel& shared_model() const { return model_; }
  std::shared_ptr<const MazeLayout> shared_layout() const { return layout_; }
  const mjData* data() const { return data_.get(); }

 private:
  MazeEnv(std::shared_ptr<const MazeLayout> layout, const MazeEnvOptions& options,
          SharedMjModel model);

  void PlaceLocalWalls(bool force);
  // Puts a centre that the last physics step moved from (x0, y0), in a free cell, into a wall
  // cell back against the crossed face, zeroing the velocity through it (see the top).
  void UndoWallBreach(double x0, double y0);
  void WriteObservation(std::span<float> obs) const;
  double GoalDistance() const;

  std::shared_ptr<const MazeLayout> layout_;
  MazeEnvOptions options_;
  SharedMjModel model_;
  MjDataPtr data_;
  WallRayCaster rays_;
  ObsSpec obs_spec_;
  ActionSpec action_spec_;
  int qpos_x_ = 0, qpos_y_ = 1, qvel_x_ = 0, qvel_y_ = 1;
  int walls_offset_ = 0, goal_offset_ = 0;
  int local_map_offset_ = -1;  // -1: no "local_map" part
  GridCell start_, goal_;
  int step_ = 0;
  bool success_ = false;
  int64_t wall_breaches_ = 0;
  GridCell wall_cell_{-1000000, -1000000};  // ball cell the mocap walls were placed for
  std::mt19937_64 rng_;
};

}  // namespace spirl::envs
