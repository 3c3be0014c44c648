#pragma once
// MJCF for the point-mass maze with D4RL maze2d's physics: a sphere (radius 0.1, density
// 1000) on two slide joints (damping 1), motors with gear 100 and ctrl clipped to [-1, 1],
// timestep 0.01, Euler, no gravity; walls are 1 x 1 boxes centred on their grid cells.

#include <string>

#include "env_spec/maze_layout.h"

namespace spirl::envs {

// How walls reach the physics engine.
enum class WallPhysics {
  // Every wall cell is a static box in the model (one model per layout). Exact D4RL
  // structure, but MuJoCo's cost grows with the wall count (~50k steps/s at 40 x 40).
  kFull,
  // The model holds kLocalWallSlots mocap boxes that the environment moves, before every
  // step, onto the wall cells of the 3 x 3 block around the ball: the only walls the ball
  // (radius 0.1, < 0.3 per step) can touch. Same contacts, one layout-independent model
  // shared by every layout, and the step cost no longer depends on the maze size.
  kLocal,
};

inline constexpr int kLocalWallSlots = 9;

// The ball's radius (the sphere geom's size).
inline constexpr double kMazeBallRadius = 0.1;

// Names the environment looks up in the compiled model.
inline constexpr const char* kBallJointX = "ball_x";
inline constexpr const char* kBallJointY = "ball_y";

// MJCF with one static box per wall cell of `layout`.
std::string BuildFullMazeMjcf(const MazeLayout& layout);

// Layout-independent MJCF with kLocalWallSlots mocap wall boxes parked far outside.
std::string BuildLocalWallMazeMjcf();

// Where unused mocap wall slot `slot` is parked (far from any maze).
inline void ParkedSlotPosition(int slot, double* xyz) {
  xyz[0] = -1000.0 - 4.0 * slot;
  xyz[1] = -1000.0;
  xyz[2] = 0.0;
}

}  // namespace spirl::envs
