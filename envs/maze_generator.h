#pragma once
// Seeded random maze layouts of any size, in two styles. Corridors: a recursive backtracker
// carves one-cell corridors on the odd lattice, then knocks out a fraction of the remaining
// inner walls so the maze has loops and is not a pure tree. Rooms: D4RL-style open fields cut
// by wall segments with doors (actor/envs/room_maze_generator.h). Every result is connected.

#include <cstdint>
#include <string>

#include "common/status.h"
#include "env_spec/maze_layout.h"
#include "envs/room_maze_generator.h"

namespace spirl::envs {

// Which family of layouts to generate.
enum class MazeStyle {
  kCorridors,  // one-cell corridors with junctions and a few loops
  kRooms,      // D4RL's random maze2d style: open rooms joined by doors
  kMixed,      // each seed picks one of the two (a fixed bit of the seed's hash)
};

// "corridors", "rooms", "mixed".
const char* MazeStyleName(MazeStyle style);
// Parses a style name (kInvalidArgument listing the names).
StatusOr<MazeStyle> ParseMazeStyle(const std::string& name);

// Knobs of the generator; the defaults give corridors with a few loops.
struct MazeGeneratorOptions {
  int rows = 20;
  int cols = 20;
  MazeStyle style = MazeStyle::kCorridors;
  // Rooms-style knobs (rows and cols above take precedence over rooms.rows/cols).
  RoomMazeOptions rooms;
  // Probability that a wall between two corridor cells is removed after carving.
  double loop_probability = 0.2;
  // For even sizes the last inner row/column is off the lattice; each cell next to a
  // corridor there opens with this probability (dead-end nooks), else stays wall.
  double edge_open_probability = 0.5;
  // Place start and goal far apart (the ends of an approximate longest shortest path).
  bool place_start_goal = true;
  // When > 0: instead, a seeded random start and a goal whose shortest-path distance is
  // closest to this fraction of the inner side (rows - 2), e.g. 0.75 -> 30 cells at 40 x 40.
  double start_goal_distance_fraction = 0.0;
};

// Generates the layout for `seed`; the same (options, seed) always gives the same layout.
// kInvalidArgument when rows or cols < 3 (rooms: < 9) or a knob is out of range.
StatusOr<MazeLayout> GenerateMaze(const MazeGeneratorOptions& options, uint64_t seed);

// Sets start and goal to the ends of an approximate diameter of the free-cell graph
// (double BFS sweep from the first free cell). The layout must have a free cell.
void PlaceStartGoalFarApart(MazeLayout& layout);

// Sets a start drawn with `seed` among the free cells and the goal whose shortest-path
// distance from it is closest to `distance` cells (ties: the first in row-major order).
void PlaceStartGoalAtDistance(MazeLayout& layout, int distance, uint64_t seed);

}  // namespace spirl::envs
