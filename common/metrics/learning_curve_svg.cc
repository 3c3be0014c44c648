#include "common/metrics/learning_curve_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/io/atomic_file.h"

namespace spirl::metrics {
namespace {

constexpr double kWidth = 640, kHeight = 400, kLeft = 70, kRight = 20, kTop = 40, kBottom = 50;
const char* const kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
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

std::string Format(const char* fmt, double a, double b = 0, double c = 0, double d = 0) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), fmt, a, b, c, d);
  return buf;
}

std::string StepLabel(double steps) {
  if (steps >= 1e6) return Format("%.1fM", steps / 1e6);
  if (steps >= 1e3) return Format("%.0fk", steps / 1e3);
  return Format("%.0f", steps);
}

}  // namespace

std::string LearningCurveSvg(const std::string& title, const std::string& y_label,
                             const std::vector<CurveSeries>& series) {
  double x_max = 1;
  for (const auto& s : series) {
    for (double x : s.x) {
      if (std::isfinite(x)) x_max = std::max(x_max, x);
    }
  }
  const double plot_w = kWidth - kLeft - kRight, plot_h = kHeight - kTop - kBottom;
  auto px = [&](double x) { return kLeft + plot_w * x / x_max; };
  auto py = [&](double y) { return kTop + plot_h * (1.0 - std::clamp(y, 0.0, 1.0)); };
  std::string svg =
      Format("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" ", kWidth,
             kHeight) +
      "font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" "
      "fill=\"white\"/>\n";
  svg += Format("<text x=\"%.0f\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">", kWidth / 2) +
         Escape(title) + "</text>\n";
  for (int i = 0; i <= 5; ++i) {  // horizontal grid and y ticks
    const double y = i / 5.0;
    svg += Format("<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>", kLeft,
                  py(y), kLeft + plot_w, py(y));
    svg += Format("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%.1f</text>\n", kLeft - 6,
                  py(y) + 4, y);
  }
  for (int i = 0; i <= 4; ++i) {  // x ticks
    const double x = x_max * i / 4.0;
    svg +=
        Format("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">", px(x), kTop + plot_h + 18) +
        StepLabel(x) + "</text>\n";
  }
  svg += Format(
      "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
      "stroke=\"#333\"/>\n",
      kLeft, kTop, plot_w, plot_h);
  svg += Format("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">environment steps</text>\n",
                kLeft + plot_w / 2, kHeight - 10);
  svg += Format("<text transform=\"translate(18,%.1f) rotate(-90)\" text-anchor=\"middle\">",
                kTop + plot_h / 2) +
         Escape(y_label) + "</text>\n";
  for (size_t k = 0; k < series.size(); ++k) {
    const CurveSeries& s = series[k];
    const char* color = kColors[k % (sizeof(kColors) / sizeof(kColors[0]))];
    std::string points;
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      points += Format("%.1f,%.1f ", px(s.x[i]), py(s.y[i]));
    }
    svg += "<polyline fill=\"none\" stroke-width=\"2\" stroke=\"" + std::string(color) +
           "\" points=\"" + points + "\"/>\n";
    // Legend in the lower right corner, where learning curves rarely are.
    const double ly = kTop + plot_h - 12 - 16.0 * static_cast<double>(series.size() - 1 - k);
    const double lx = kLeft + plot_w - 150;
    svg += Format("<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke-width=\"2\" ", lx,
                  ly - 4, lx + 20, ly - 4) +
           "stroke=\"" + color + "\"/>" + Format("<text x=\"%.1f\" y=\"%.1f\">", lx + 26, ly) +
           Escape(s.name) + "</text>\n";
  }
  svg += "</svg>\n";
  return svg;
}

Status WriteLearningCurveSvg(const std::string& path, const std::string& title,
                             const std::string& y_label, const std::vector<CurveSeries>& series) {
  return io::WriteFileAtomically(path, LearningCurveSvg(title, y_label, series));
}

}  // namespace spirl::metrics
