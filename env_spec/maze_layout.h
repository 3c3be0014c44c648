#pragma once
// A maze layout on a unit grid: walls, free cells, an optional start and goal. Plain-text
// form: one row per line, '#' wall, '.' free, 'S' start, 'G' goal (both also free). Row 0 is
// the first line; cell (row, col) covers world x in [col, col+1], y in [row, row+1].

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"

namespace spirl::envs {

// A grid cell by row and column.
struct GridCell {
  int row = 0;
  int col = 0;
  friend bool operator==(const GridCell&, const GridCell&) = default;
};

// An immutable-by-convention grid of walls with optional start and goal cells. Cells outside
// the grid count as walls.
class MazeLayout {
 public:
  // A rows x cols grid with every cell free.
  MazeLayout(int rows, int cols);

  // Parses the plain-text form. Errors (kInvalidArgument) name `source` and the line and
  // column at fault: unknown characters, ragged rows, a second 'S' or 'G', an empty layout.
  // Blank lines at the end and '\r' line endings are accepted.
  static StatusOr<MazeLayout> Parse(std::string_view text, std::string_view source = "<layout>");
  // Reads and parses a layout file (kNotFound when it cannot be read).
  static StatusOr<MazeLayout> Load(const std::string& path);

  // The plain-text form, one row per line, each ending in '\n'; Parse(ToText()) round-trips.
  std::string ToText() const;

  int rows() const { return rows_; }
  int cols() const { return cols_; }
  bool InBounds(int row, int col) const {
    return row >= 0 && col >= 0 && row < rows_ && col < cols_;
  }
  bool IsWall(int row, int col) const {
    return !InBounds(row, col) || walls_[static_cast<size_t>(row) * cols_ + col] != 0;
  }
  bool IsWall(GridCell cell) const { return IsWall(cell.row, cell.col); }
  void SetWall(int row, int col, bool wall);

  const std::optional<GridCell>& start() const { return start_; }
  const std::optional<GridCell>& goal() const { return goal_; }
  // Start and goal must be free in-bounds cells (checked).
  void set_start(GridCell cell);
  void set_goal(GridCell cell);

  // Every free cell in row-major order.
  std::vector<GridCell> FreeCells() const;
  int CountFree() const;

  // A short label for logs and pictures ("demo", "random 20x20 seed=7", a file name).
  const std::string& name() const { return name_; }
  void set_name(std::string name) { name_ = std::move(name); }

  // Same grid, start and goal (the name is not compared).
  friend bool operator==(const MazeLayout& a, const MazeLayout& b) {
    return a.rows_ == b.rows_ && a.cols_ == b.cols_ && a.walls_ == b.walls_ &&
           a.start_ == b.start_ && a.goal_ == b.goal_;
  }

 private:
  int rows_ = 0;
  int cols_ = 0;
  std::vector<uint8_t> walls_;
  std::optional<GridCell> start_;
  std::optional<GridCell> goal_;
  std::string name_;
};

}  // namespace spirl::envs
