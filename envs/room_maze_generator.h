#pragma once
// Seeded "rooms" layouts in the style of D4RL's random maze2d layouts (the ones SPiRL's data
// and 40 x 40 target task use): an open field partitioned by straight wall segments, each
// with a one-cell door framed by jambs, placed where walls are still sparse until a target
// fraction of the field is wall. Pockets cut off from the largest open region are filled,
// so every result is connected.

#include <cstdint>

#include "common/status.h"
#include "env_spec/maze_layout.h"

namespace spirl::envs {

// Knobs of the rooms generator; defaults follow D4RL's layout sampler.
struct RoomMazeOptions {
  int rows = 20;  // including the one-cell outer wall on every side
  int cols = 20;
  double wall_coverage = 0.25;     // stop once this fraction of the inner field is wall
  double min_wall_fraction = 0.3;  // wall segment length, as a fraction of the inner side
  double max_wall_fraction = 0.5;
  // Higher values keep segments further from existing walls (less overlap).
  double spread_temperature = 20.0;
};

// Checks the options (kInvalidArgument naming the field).
Status ValidateRoomMazeOptions(const RoomMazeOptions& options);

// Generates the layout for `seed` (no start or goal set); the same (options, seed) always
// gives the same layout.
StatusOr<MazeLayout> GenerateRoomMaze(const RoomMazeOptions& options, uint64_t seed);

}  // namespace spirl::envs
