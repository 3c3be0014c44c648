#include "envs/maze_generator.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "envs/grid_distance.h"
#include "envs/seeding.h"

namespace spirl::envs {
namespace {

constexpr int kGeneratorDr[4] = {-1, 1, 0, 0};
constexpr int kGeneratorDc[4] = {0, 0, -1, 1};

// Carves corridors between lattice cells (odd row, odd col) with an iterative backtracker.
void CarveLattice(MazeLayout& layout, std::mt19937_64& rng) {
  const int lattice_rows = (layout.rows() - 1) / 2;
  const int lattice_cols = (layout.cols() - 1) / 2;
  std::vector<uint8_t> visited(static_cast<size_t>(lattice_rows) * lattice_cols, 0);
  auto visit = [&](int i, int j) {
    visited[static_cast<size_t>(i) * lattice_cols + j] = 1;
    layout.SetWall(2 * i + 1, 2 * j + 1, false);
  };
  std::vector<GridCell> stack;  // lattice coordinates
  const GridCell first{UniformIndex(rng, lattice_rows), UniformIndex(rng, lattice_cols)};
  visit(first.row, first.col);
  stack.push_back(first);
  while (!stack.empty()) {
    const GridCell cell = stack.back();
    int options[4];
    int count = 0;
    for (int k = 0; k < 4; ++k) {
      const int i = cell.row + kGeneratorDr[k], j = cell.col + kGeneratorDc[k];
      if (i < 0 || j < 0 || i >= lattice_rows || j >= lattice_cols) continue;
      if (!visited[static_cast<size_t>(i) * lattice_cols + j]) options[count++] = k;
    }
    if (count == 0) {
      stack.pop_back();
      continue;
    }
    const int k = options[UniformIndex(rng, count)];
    const int i = cell.row + kGeneratorDr[k], j = cell.col + kGeneratorDc[k];
    layout.SetWall(2 * cell.row + 1 + kGeneratorDr[k], 2 * cell.col + 1 + kGeneratorDc[k], false);
    visit(i, j);
    stack.push_back({i, j});
  }
}

// Opens walls that separate two lattice cells with probability p (adds loops).
void AddLoops(MazeLayout& layout, double p, std::mt19937_64& rng) {
  const int max_row = 2 * ((layout.rows() - 1) / 2) - 1;
  const int max_col = 2 * ((layout.cols() - 1) / 2) - 1;
  for (int r = 1; r <= max_row; ++r) {
    for (int c = 1; c <= max_col; ++c) {
      if ((r % 2) == (c % 2)) continue;  // lattice cells and pillars are not separators
      if (!layout.IsWall(r, c)) continue;
      if (UniformUnit(rng) < p) layout.SetWall(r, c, false);
    }
  }
}

// For even sizes: opens cells of the off-lattice last inner row/column next to corridors.
void OpenEdges(MazeLayout& layout, double p, std::mt19937_64& rng) {
  const int rows = layout.rows(), cols = layout.cols();
  if (rows % 2 == 0) {
    for (int c = 1; c < cols - 1; ++c) {
      if (!layout.IsWall(rows - 3, c) && UniformUnit(rng) < p) layout.SetWall(rows - 2, c, false);
    }
  }
  if (cols % 2 == 0) {
    for (int r = 1; r < rows - 1; ++r) {
      if (!layout.IsWall(r, cols - 3) && UniformUnit(rng) < p) layout.SetWall(r, cols - 2, false);
    }
  }
}

}  // namespace

const char* MazeStyleName(MazeStyle style) {
  switch (style) {
    case MazeStyle::kCorridors:
      return "corridors";
    case MazeStyle::kRooms:
      return "rooms";
    case MazeStyle::kMixed:
      return "mixed";
  }
  return "?";
}

StatusOr<MazeStyle> ParseMazeStyle(const std::string& name) {
  for (MazeStyle style : {MazeStyle::kCorridors, MazeStyle::kRooms, MazeStyle::kMixed}) {
    if (name == MazeStyleName(style)) return style;
  }
  return InvalidArgumentError("unknown maze style '" + name +
                              "' (expected corridors, rooms or mixed)");
}

void PlaceStartGoalFarApart(MazeLayout& layout) {
  const std::vector<GridCell> free = layout.FreeCells();
  SPIRL_CHECK(!free.empty(), "layout has no free cell");
  const GridCell a = GridDistances(layout, free.front()).Farthest();
  const GridCell b = GridDistances(layout, a).Farthest();
  layout.set_start(a);
  layout.set_goal(b);
}

void PlaceStartGoalAtDistance(MazeLayout& layout, int distance, uint64_t seed) {
  const std::vector<GridCell> free = layout.FreeCells();
  SPIRL_CHECK(!free.empty(), "layout has no free cell");
  std::mt19937_64 rng(DeriveSeed(seed, 0x60a1));
  const GridCell start = free[UniformIndex(rng, static_cast<int>(free.size()))];
  const GridDistances distances(layout, start);
  GridCell goal = start;
  int best_error = -1;
  for (const GridCell& cell : free) {
    const int d = distances.At(cell);
    if (d == GridDistances::kUnreachable) continue;
    const int error = d > distance ? d - distance : distance - d;
    if (best_error < 0 || error < best_error) best_error = error, goal = cell;
  }
  layout.set_start(start);
  layout.set_goal(goal);
}

namespace {

void PlaceStartGoal(const MazeGeneratorOptions& options, uint64_t seed, MazeLayout& layout) {
  if (!options.place_start_goal) return;
  if (options.start_goal_distance_fraction > 0.0) {
    const int distance =
        static_cast<int>(std::lround(options.start_goal_distance_fraction * (options.rows - 2)));
    PlaceStartGoalAtDistance(layout, std::max(distance, 1), seed);
  } else {
    PlaceStartGoalFarApart(layout);
  }
}

}  // namespace

StatusOr<MazeLayout> GenerateMaze(const MazeGeneratorOptions& options, uint64_t seed) {
  if (options.rows < 3 || options.cols < 3) {
    return InvalidArgumentError("a random maze needs at least 3 x 3 cells, got " +
                                std::to_string(options.rows) + " x " +
                                std::to_string(options.cols));
  }
  if (!(options.start_goal_distance_fraction >= 0.0 &&
        options.start_goal_distance_fraction <= 10.0))
    return InvalidArgumentError("start_goal_distance_fraction must be in [0, 10]");
  for (double p : {options.loop_probability, options.edge_open_probability}) {
    if (!(p >= 0.0 && p <= 1.0))
      return InvalidArgumentError("maze generator probabilities must be in [0, 1]");
  }
  MazeStyle style = options.style;
  if (style == MazeStyle::kMixed) {
    style = (DeriveSeed(seed, 0x571e) & 1) ? MazeStyle::kRooms : MazeStyle::kCorridors;
  }
  if (style == MazeStyle::kRooms) {
    RoomMazeOptions rooms = options.rooms;
    rooms.rows = options.rows;
    rooms.cols = options.cols;
    SPIRL_ASSIGN_OR_RETURN(MazeLayout layout, GenerateRoomMaze(rooms, seed));
    PlaceStartGoal(options, seed, layout);
    return layout;
  }
  std::mt19937_64 rng(seed);
  MazeLayout layout(options.rows, options.cols);
  for (int r = 0; r < options.rows; ++r) {
    for (int c = 0; c < options.cols; ++c) layout.SetWall(r, c, true);
  }
  CarveLattice(layout, rng);
  AddLoops(layout, options.loop_probability, rng);
  OpenEdges(layout, options.edge_open_probability, rng);
  PlaceStartGoal(options, seed, layout);
  layout.set_name("random " + std::to_string(options.rows) + "x" + std::to_string(options.cols) +
                  " seed=" + std::to_string(seed));
  return layout;
}

}  // namespace spirl::envs
