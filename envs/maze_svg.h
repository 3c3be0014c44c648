#pragma once
// Top-down pictures of maze layouts with trajectories drawn on them, as standalone SVG
// (no dependencies): walls in grey, each trajectory a coloured polyline from a green start
// dot to its end, the goal as a red ring. Several panels are laid out in a grid.

#include <optional>
#include <string>
#include <vector>

#include "env_spec/maze_layout.h"

namespace spirl::envs {

// A path of ball positions (x0, y0, x1, y1, ...) in world coordinates.
struct MazeTrajectory {
  std::vector<float> xy;
  std::optional<std::pair<float, float>> goal;  // goal centre, drawn as a ring
  bool success = true;                          // failed ones are drawn dashed
};

// One layout with its trajectories and a caption.
struct MazePanel {
  MazeLayout layout{1, 1};
  std::vector<MazeTrajectory> trajectories;
  std::string title;
};

// Picture settings.
struct MazeSvgOptions {
  int columns = 2;          // panels per row
  double cell_pixels = 16;  // size of one grid cell
  int stride = 2;           // draw every stride-th trajectory point
};

// The SVG document for `panels` (at least one).
std::string RenderMazeSvg(const std::vector<MazePanel>& panels, const MazeSvgOptions& options = {});

}  // namespace spirl::envs
