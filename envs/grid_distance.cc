#include "envs/grid_distance.h"

#include <algorithm>

namespace spirl::envs {
namespace {

constexpr int kDr[4] = {-1, 1, 0, 0};
constexpr int kDc[4] = {0, 0, -1, 1};

}  // namespace

GridDistances::GridDistances(const MazeLayout& layout, GridCell source)
    : rows_(layout.rows()), cols_(layout.cols()) {
  SPIRL_CHECK(!layout.IsWall(source), "BFS source must be a free cell");
  distance_.assign(static_cast<size_t>(rows_) * cols_, kUnreachable);
  std::vector<GridCell> queue;
  queue.reserve(distance_.size());
  queue.push_back(source);
  distance_[static_cast<size_t>(source.row) * cols_ + source.col] = 0;
  for (size_t head = 0; head < queue.size(); ++head) {
    const GridCell cell = queue[head];
    const int next = distance_[static_cast<size_t>(cell.row) * cols_ + cell.col] + 1;
    for (int k = 0; k < 4; ++k) {
      const GridCell n{cell.row + kDr[k], cell.col + kDc[k]};
      if (layout.IsWall(n)) continue;
      int& d = distance_[static_cast<size_t>(n.row) * cols_ + n.col];
      if (d != kUnreachable) continue;
      d = next;
      queue.push_back(n);
    }
  }
  reachable_ = static_cast<int>(queue.size());
}

int GridDistances::At(GridCell cell) const {
  if (cell.row < 0 || cell.col < 0 || cell.row >= rows_ || cell.col >= cols_) return kUnreachable;
  return distance_[static_cast<size_t>(cell.row) * cols_ + cell.col];
}

GridCell GridDistances::Farthest() const {
  auto it = std::max_element(distance_.begin(), distance_.end());
  const int index = static_cast<int>(it - distance_.begin());
  return {index / cols_, index % cols_};
}

std::vector<GridCell> GridDistances::PathTo(GridCell target) const {
  int d = At(target);
  if (d == kUnreachable) return {};
  std::vector<GridCell> path(static_cast<size_t>(d) + 1);
  GridCell cell = target;
  path[d] = cell;
  while (d > 0) {
    for (int k = 0; k < 4; ++k) {
      const GridCell n{cell.row + kDr[k], cell.col + kDc[k]};
      if (At(n) == d - 1) {
        cell = n;
        break;
      }
    }
    --d;
    path[d] = cell;
  }
  return path;
}

bool IsConnected(const MazeLayout& layout) {
  const std::vector<GridCell> free = layout.FreeCells();
  if (free.empty()) return false;
  return GridDistances(layout, free.front()).reachable() == static_cast<int>(free.size());
}

}  // namespace spirl::envs
