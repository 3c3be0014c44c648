#pragma once
// Seeded random maze layouts of any size: a recursive backtracker carves one-cell corridors
// on the odd lattice, then knocks out a fraction of the remaining inner walls so the maze
// has loops and is not a pure tree. Every result is connected.

#include <cstdint>

#include "actor/envs/maze_layout.h"
#include "common/status.h"

namespace spirl::actor {

// Knobs of the generator; the defaults give D4RL-like corridors with a few loops.
struct MazeGeneratorOptions {
  int rows = 20;
  int cols = 20;
  // Probability that a wall between two corridor cells is removed after carving.
  double loop_probability = 0.2;
  // For even sizes the last inner row/column is off the lattice; each cell next to a
  // corridor there opens with this probability (dead-end nooks), else stays wall.
  double edge_open_probability = 0.5;
  // Place start and goal far apart (the ends of an approximate longest shortest path).
  bool place_start_goal = true;
};

// Generates the layout for `seed`; the same (options, seed) always gives the same layout.
// kInvalidArgument when rows or cols < 3 or a probability is outside [0, 1].
StatusOr<MazeLayout> GenerateMaze(const MazeGeneratorOptions& options, uint64_t seed);

// Sets start and goal to the ends of an approximate diameter of the free-cell graph
// (double BFS sweep from the first free cell). The layout must have a free cell.
void PlaceStartGoalFarApart(MazeLayout& layout);

}  // namespace spirl::actor
