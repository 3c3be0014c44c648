#pragma once
// A learning-curve picture (SVG) drawn from metrics rows: success rate against environment
// steps, one polyline per series, with axes and a legend. Self-contained (no plotting
// dependency), so `spirl run` can always write the picture it reports.

#include <string>
#include <vector>

#include "common/status.h"

namespace spirl::metrics {

struct CurveSeries {
  std::string name;
  std::vector<double> x;  // environment steps
  std::vector<double> y;  // in [0, 1] (NaN points are skipped)
};

// The SVG document. `y_label` names the vertical axis (0..1).
std::string LearningCurveSvg(const std::string& title, const std::string& y_label,
                             const std::vector<CurveSeries>& series);

// Writes LearningCurveSvg(...) to `path` atomically.
Status WriteLearningCurveSvg(const std::string& path, const std::string& title,
                             const std::string& y_label, const std::vector<CurveSeries>& series);

}  // namespace spirl::metrics
