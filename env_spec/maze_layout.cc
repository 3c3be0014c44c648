#include "env_spec/maze_layout.h"

#include <fstream>
#include <sstream>

namespace spirl::envs {
namespace {

std::string Where(std::string_view source, int line, int column) {
  return std::string(source) + ":" + std::to_string(line) + ":" + std::to_string(column) + ": ";
}

std::string Printable(char c) {
  if (c >= 0x20 && c < 0x7f) return std::string("'") + c + "'";
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "byte 0x%02x", static_cast<unsigned char>(c));
  return buffer;
}

}  // namespace

MazeLayout::MazeLayout(int rows, int cols) : rows_(rows), cols_(cols) {
  SPIRL_CHECK(rows > 0 && cols > 0, "a maze layout needs at least one row and one column");
  walls_.assign(static_cast<size_t>(rows) * cols, 0);
}

void MazeLayout::SetWall(int row, int col, bool wall) {
  SPIRL_CHECK(InBounds(row, col), "SetWall outside the grid");
  walls_[static_cast<size_t>(row) * cols_ + col] = wall ? 1 : 0;
}

void MazeLayout::set_start(GridCell cell) {
  SPIRL_CHECK(!IsWall(cell), "the start must be a free cell");
  start_ = cell;
}

void MazeLayout::set_goal(GridCell cell) {
  SPIRL_CHECK(!IsWall(cell), "the goal must be a free cell");
  goal_ = cell;
}

std::vector<GridCell> MazeLayout::FreeCells() const {
  std::vector<GridCell> cells;
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      if (!IsWall(r, c)) cells.push_back({r, c});
    }
  }
  return cells;
}

int MazeLayout::CountFree() const {
  int free = 0;
  for (uint8_t wall : walls_) free += wall == 0;
  return free;
}

StatusOr<MazeLayout> MazeLayout::Parse(std::string_view text, std::string_view source) {
  std::vector<std::string_view> lines;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    begin = end + 1;
  }
  while (!lines.empty() && lines.back().empty()) lines.pop_back();
  if (lines.empty()) return InvalidArgumentError(std::string(source) + ": empty maze layout");

  const int rows = static_cast<int>(lines.size());
  const int cols = static_cast<int>(lines[0].size());
  if (cols == 0) return InvalidArgumentError(Where(source, 1, 1) + "empty row");
  MazeLayout layout(rows, cols);
  for (int r = 0; r < rows; ++r) {
    const std::string_view line = lines[r];
    if (static_cast<int>(line.size()) != cols) {
      const int column = static_cast<int>(std::min(line.size(), static_cast<size_t>(cols))) + 1;
      return InvalidArgumentError(Where(source, r + 1, column) + "row has " +
                                  std::to_string(line.size()) + " columns, expected " +
                                  std::to_string(cols) + " like line 1");
    }
    for (int c = 0; c < cols; ++c) {
      switch (line[c]) {
        case '#':
          layout.SetWall(r, c, true);
          break;
        case '.':
          break;
        case 'S':
          if (layout.start_)
            return InvalidArgumentError(Where(source, r + 1, c + 1) + "second start 'S'");
          layout.start_ = GridCell{r, c};
          break;
        case 'G':
          if (layout.goal_)
            return InvalidArgumentError(Where(source, r + 1, c + 1) + "second goal 'G'");
          layout.goal_ = GridCell{r, c};
          break;
        default:
          return InvalidArgumentError(Where(source, r + 1, c + 1) + "unknown character " +
                                      Printable(line[c]) + " (expected '#', '.', 'S' or 'G')");
      }
    }
  }
  if (layout.CountFree() == 0)
    return InvalidArgumentError(std::string(source) + ": layout has no free cell");
  layout.name_ = std::string(source);
  return layout;
}

StatusOr<MazeLayout> MazeLayout::Load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("cannot read maze layout file '" + path + "'");
  std::ostringstream contents;
  contents << in.rdbuf();
  return Parse(contents.str(), path);
}

std::string MazeLayout::ToText() const {
  std::string text;
  text.reserve(static_cast<size_t>(rows_) * (cols_ + 1));
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      char ch = IsWall(r, c) ? '#' : '.';
      if (start_ && *start_ == GridCell{r, c}) ch = 'S';
      if (goal_ && *goal_ == GridCell{r, c}) ch = 'G';
      text += ch;
    }
    text += '\n';
  }
  return text;
}

}  // namespace spirl::envs
