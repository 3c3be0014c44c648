#pragma once
// Breadth-first distances over the free cells of a layout (4-connected, unit steps): the
// shared primitive of the maze generator (connectivity, far-apart start and goal) and the
// collector's planner (shortest paths).

#include <vector>

#include "env_spec/maze_layout.h"

namespace spirl::envs {

// Distances in steps from one source cell to every cell; -1 for walls and unreachable cells.
class GridDistances {
 public:
  static constexpr int kUnreachable = -1;

  // BFS from `source`, which must be a free cell (checked).
  GridDistances(const MazeLayout& layout, GridCell source);

  int At(GridCell cell) const;
  int rows() const { return rows_; }
  int cols() const { return cols_; }
  // Number of cells with a finite distance (the source included).
  int reachable() const { return reachable_; }
  // A reachable cell with the largest distance (the first in row-major order on ties).
  GridCell Farthest() const;
  // A shortest path, source first and `target` last; empty when
  // `target` is unreachable. Ties between equal-length paths break in a fixed order.
  std::vector<GridCell> PathTo(GridCell target) const;

 private:
  int rows_;
  int cols_;
  int reachable_ = 0;
  std::vector<int> distance_;
};

// True when every free cell is reachable from every other (and there is at least one).
bool IsConnected(const MazeLayout& layout);

}  // namespace spirl::envs
