#include "envs/maze_svg.h"

#include <algorithm>
#include <cstdio>

#include "common/status.h"

namespace spirl::envs {
namespace {

constexpr const char* kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b",
                                    "#e377c2", "#17becf", "#bcbd22", "#d62728", "#7f7f7f"};
constexpr double kTitleHeight = 22.0;
constexpr double kMargin = 10.0;

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else
      out += c;
  }
  return out;
}

void Append(std::string& out, const char* format, auto... args) {
  char buffer[512];
  const int n = std::snprintf(buffer, sizeof(buffer), format, args...);
  out.append(buffer, static_cast<size_t>(std::min(n, static_cast<int>(sizeof(buffer)) - 1)));
}

void RenderPanel(const MazePanel& panel, double ox, double oy, const MazeSvgOptions& o,
                 std::string& out) {
  const double s = o.cell_pixels;
  const MazeLayout& layout = panel.layout;
  Append(out, "<text x=\"%.1f\" y=\"%.1f\" font-family=\"sans-serif\" font-size=\"13\">%s</text>\n",
         ox, oy + 15.0, Escape(panel.title).c_str());
  oy += kTitleHeight;
  Append(out, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"#fbfbf8\"/>\n", ox,
         oy, layout.cols() * s, layout.rows() * s);
  // Walls as horizontal runs, one rect per run.
  out += "<g fill=\"#55595f\">\n";
  for (int r = 0; r < layout.rows(); ++r) {
    for (int c = 0; c < layout.cols();) {
      if (!layout.IsWall(r, c)) {
        ++c;
        continue;
      }
      const int begin = c;
      while (c < layout.cols() && layout.IsWall(r, c)) ++c;
      Append(out, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\"/>\n", ox + begin * s,
             oy + r * s, (c - begin) * s, s);
    }
  }
  out += "</g>\n";
  auto px = [&](float x) { return ox + x * s; };
  auto py = [&](float y) { return oy + y * s; };
  if (layout.start() && panel.trajectories.empty()) {
    Append(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"#2ca02c\"/>\n",
           px(layout.start()->col + 0.5f), py(layout.start()->row + 0.5f), 0.35 * s);
  }
  if (layout.goal() && panel.trajectories.empty()) {
    Append(out,
           "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"none\" stroke=\"#d62728\" "
           "stroke-width=\"2\"/>\n",
           px(layout.goal()->col + 0.5f), py(layout.goal()->row + 0.5f), 0.4 * s);
  }
  for (size_t i = 0; i < panel.trajectories.size(); ++i) {
    const MazeTrajectory& t = panel.trajectories[i];
    const size_t points = t.xy.size() / 2;
    if (points == 0) continue;
    const char* colour = kPalette[i % (sizeof(kPalette) / sizeof(kPalette[0]))];
    Append(out,
           "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\" stroke-opacity=\"0.85\"%s "
           "points=\"",
           colour, t.success ? "" : " stroke-dasharray=\"4 3\"");
    const size_t stride = static_cast<size_t>(std::max(1, o.stride));
    for (size_t p = 0; p < points; p += stride)
      Append(out, "%.1f,%.1f ", px(t.xy[2 * p]), py(t.xy[2 * p + 1]));
    Append(out, "%.1f,%.1f\"/>\n", px(t.xy[2 * points - 2]), py(t.xy[2 * points - 1]));
    Append(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"#2ca02c\"/>\n", px(t.xy[0]),
           py(t.xy[1]), 0.25 * s);
    if (t.goal) {
      Append(out,
             "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"none\" stroke=\"#d62728\" "
             "stroke-width=\"2\"/>\n",
             px(t.goal->first), py(t.goal->second), 0.35 * s);
    }
  }
}

}  // namespace

std::string RenderMazeSvg(const std::vector<MazePanel>& panels, const MazeSvgOptions& options) {
  SPIRL_CHECK(!panels.empty() && options.columns > 0 && options.cell_pixels > 0,
              "RenderMazeSvg: bad arguments");
  double panel_width = 0, panel_height = 0;
  for (const MazePanel& panel : panels) {
    panel_width = std::max(panel_width, panel.layout.cols() * options.cell_pixels);
    panel_height = std::max(panel_height, panel.layout.rows() * options.cell_pixels + kTitleHeight);
  }
  const int columns = std::min<int>(options.columns, static_cast<int>(panels.size()));
  const int rows = (static_cast<int>(panels.size()) + columns - 1) / columns;
  const double width = kMargin + columns * (panel_width + kMargin);
  const double height = kMargin + rows * (panel_height + kMargin);
  std::string out;
  Append(out,
         "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" viewBox=\"0 0 "
         "%.0f %.0f\">\n"
         "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
         width, height, width, height);
  for (size_t i = 0; i < panels.size(); ++i) {
    const double ox = kMargin + (i % columns) * (panel_width + kMargin);
    const double oy = kMargin + (i / columns) * (panel_height + kMargin);
    RenderPanel(panels[i], ox, oy, options, out);
  }
  out += "</svg>\n";
  return out;
}

}  // namespace spirl::envs
