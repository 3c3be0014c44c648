#include "envs/room_maze_generator.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "envs/seeding.h"

namespace spirl::envs {
namespace {

constexpr int kMinInnerSide = 7;  // room for a 5-cell-wide placement window and a 3-cell wall
constexpr int kWindowWidth = 5;   // a segment is scored by the walls within 2 cells of it
// Redraw when sealed-off pockets add more than this fraction of the field to the walls.
constexpr double kMaxSealedFraction = 0.12;

// The inner field (without the outer wall) as a 0/1 grid with a summed-area table for the
// wall density of placement windows.
class Field {
 public:
  Field(int rows, int cols) : rows_(rows), cols_(cols), wall_(size_t(rows) * cols, 0) {}

  int rows() const { return rows_; }
  int cols() const { return cols_; }
  bool wall(int r, int c) const { return wall_[size_t(r) * cols_ + c] != 0; }
  void Set(int r, int c, bool is_wall) {
    if (r < 0 || c < 0 || r >= rows_ || c >= cols_) return;
    uint8_t& cell = wall_[size_t(r) * cols_ + c];
    walls_ += int(is_wall) - int(cell);
    cell = is_wall ? 1 : 0;
  }
  double coverage() const { return double(walls_) / double(wall_.size()); }

  // Rebuilds the summed-area table; call before WindowSum after edits.
  void Integrate() {
    sums_.assign(size_t(rows_ + 1) * (cols_ + 1), 0);
    for (int r = 0; r < rows_; ++r) {
      for (int c = 0; c < cols_; ++c) {
        sums_[Index(r + 1, c + 1)] =
            wall(r, c) + sums_[Index(r, c + 1)] + sums_[Index(r + 1, c)] - sums_[Index(r, c)];
      }
    }
  }
  // Walls in rows [r0, r0 + h) x cols [c0, c0 + w).
  int WindowSum(int r0, int c0, int h, int w) const {
    return sums_[Index(r0 + h, c0 + w)] - sums_[Index(r0, c0 + w)] - sums_[Index(r0 + h, c0)] +
           sums_[Index(r0, c0)];
  }

 private:
  size_t Index(int r, int c) const { return size_t(r) * (cols_ + 1) + c; }
  int rows_, cols_, walls_ = 0;
  std::vector<uint8_t> wall_;
  std::vector<int> sums_;
};

// A placement: the segment covers `length` cells from (row, col) along its orientation.
struct Segment {
  bool vertical = true;
  int row = 0, col = 0, length = 0, door = 0;
};

// Draws where the next segment goes: windows with fewer walls are exponentially likelier.
Segment SampleSegment(Field& field, const RoomMazeOptions& o, std::mt19937_64& rng) {
  Segment s;
  s.vertical = UniformUnit(rng) < 0.5;
  const int along = s.vertical ? field.rows() : field.cols();
  const int across = s.vertical ? field.cols() : field.rows();
  const double lo = o.min_wall_fraction * along, hi = o.max_wall_fraction * along;
  s.length = std::clamp(static_cast<int>((hi - lo) * UniformUnit(rng) + lo), 3, along);
  s.door = 1 + UniformIndex(rng, s.length - 2);

  field.Integrate();
  const int starts = along - s.length + 1;        // along-axis start positions
  const int lines = across - (kWindowWidth - 1);  // across-axis centre positions
  std::vector<double> weight(size_t(starts) * lines);
  double total = 0.0;
  for (int a = 0; a < starts; ++a) {
    for (int b = 0; b < lines; ++b) {
      const int sum = s.vertical ? field.WindowSum(a, b, s.length, kWindowWidth)
                                 : field.WindowSum(b, a, kWindowWidth, s.length);
      const double density = double(sum) / double(kWindowWidth * s.length);
      total += weight[size_t(a) * lines + b] = std::exp(-o.spread_temperature * density);
    }
  }
  double pick = UniformUnit(rng) * total;
  size_t chosen = weight.size() - 1;
  for (size_t k = 0; k < weight.size(); ++k) {
    if ((pick -= weight[k]) < 0.0) {
      chosen = k;
      break;
    }
  }
  const int a = static_cast<int>(chosen / lines), centre = static_cast<int>(chosen % lines) + 2;
  s.row = s.vertical ? a : centre;
  s.col = s.vertical ? centre : a;
  return s;
}

// Builds the wall with its door; the door's diagonal neighbours become jambs.
void PlaceSegment(Field& field, const Segment& s) {
  const int dr = s.vertical ? 1 : 0, dc = s.vertical ? 0 : 1;
  for (int k = 0; k < s.length; ++k) field.Set(s.row + k * dr, s.col + k * dc, true);
  const int door_r = s.row + s.door * dr, door_c = s.col + s.door * dc;
  field.Set(door_r, door_c, false);
  for (int along : {-1, 1}) {
    for (int side : {-1, 1}) {
      field.Set(door_r + along * dr + side * dc, door_c + along * dc + side * dr, true);
    }
  }
}

// Walls every free cell outside the largest 4-connected free region.
void KeepLargestRegion(MazeLayout& layout) {
  const int rows = layout.rows(), cols = layout.cols();
  std::vector<int> label(size_t(rows) * cols, -1);
  std::vector<int> sizes;
  std::vector<GridCell> queue;
  for (const GridCell& seed : layout.FreeCells()) {
    if (label[size_t(seed.row) * cols + seed.col] >= 0) continue;
    const int id = static_cast<int>(sizes.size());
    sizes.push_back(0);
    queue.assign(1, seed);
    label[size_t(seed.row) * cols + seed.col] = id;
    for (size_t head = 0; head < queue.size(); ++head) {
      const GridCell cell = queue[head];
      ++sizes[id];
      const GridCell next[4] = {{cell.row - 1, cell.col},
                                {cell.row + 1, cell.col},
                                {cell.row, cell.col - 1},
                                {cell.row, cell.col + 1}};
      for (const GridCell& n : next) {
        if (layout.IsWall(n) || label[size_t(n.row) * cols + n.col] >= 0) continue;
        label[size_t(n.row) * cols + n.col] = id;
        queue.push_back(n);
      }
    }
  }
  const int keep = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int id = label[size_t(r) * cols + c];
      if (id >= 0 && id != keep) layout.SetWall(r, c, true);
    }
  }
}

}  // namespace

Status ValidateRoomMazeOptions(const RoomMazeOptions& o) {
  if (o.rows - 2 < kMinInnerSide || o.cols - 2 < kMinInnerSide) {
    return InvalidArgumentError("a rooms maze needs at least " + std::to_string(kMinInnerSide + 2) +
                                " x " + std::to_string(kMinInnerSide + 2) + " cells, got " +
                                std::to_string(o.rows) + " x " + std::to_string(o.cols));
  }
  if (!(o.wall_coverage > 0.0 && o.wall_coverage <= 0.5))
    return InvalidArgumentError("rooms wall_coverage must be in (0, 0.5]");
  if (!(o.min_wall_fraction > 0.0 && o.min_wall_fraction <= o.max_wall_fraction &&
        o.max_wall_fraction <= 1.0))
    return InvalidArgumentError(
        "rooms wall fractions must satisfy 0 < min_wall_fraction <= max_wall_fraction <= 1");
  if (!(o.spread_temperature >= 0.0 && o.spread_temperature <= 1000.0))
    return InvalidArgumentError("rooms spread_temperature must be in [0, 1000]");
  return OkStatus();
}

namespace {

// One draw of the sampler: segments until the coverage is reached, then pockets filled.
StatusOr<MazeLayout> DrawRoomMaze(const RoomMazeOptions& options, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Field field(options.rows - 2, options.cols - 2);
  // Each segment adds at least one wall cell net of its door, so this bound is never reached
  // for coverages <= 0.5; it only guards against an endless loop.
  for (int placed = 0; field.coverage() < options.wall_coverage; ++placed) {
    if (placed > 100000) return InternalError("rooms generator did not reach its wall coverage");
    PlaceSegment(field, SampleSegment(field, options, rng));
  }
  MazeLayout layout(options.rows, options.cols);
  for (int r = 0; r < options.rows; ++r) {
    for (int c = 0; c < options.cols; ++c) {
      const bool border = r == 0 || c == 0 || r == options.rows - 1 || c == options.cols - 1;
      layout.SetWall(r, c, border || field.wall(r - 1, c - 1));
    }
  }
  KeepLargestRegion(layout);
  return layout;
}

}  // namespace

StatusOr<MazeLayout> GenerateRoomMaze(const RoomMazeOptions& options, uint64_t seed) {
  SPIRL_RETURN_IF_ERROR(ValidateRoomMazeOptions(options));
  // Doors blocked by later segments can seal off large pockets; such draws waste much of the
  // field, so they are redrawn from a derived seed (deterministically).
  const int inner = (options.rows - 2) * (options.cols - 2);
  const int max_walls = static_cast<int>(inner * (options.wall_coverage + kMaxSealedFraction));
  StatusOr<MazeLayout> layout = InternalError("unreachable");
  for (uint64_t attempt = 0; attempt < 32; ++attempt) {
    layout = DrawRoomMaze(options, attempt == 0 ? seed : DeriveSeed(seed, attempt));
    if (!layout.ok()) return layout.status();
    const int walls = layout->rows() * layout->cols() - layout->CountFree() -
                      (2 * options.rows + 2 * options.cols - 4);
    if (walls <= max_walls) break;
  }
  layout->set_name("rooms " + std::to_string(options.rows) + "x" + std::to_string(options.cols) +
                   " seed=" + std::to_string(seed));
  return layout;
}

}  // namespace spirl::envs
