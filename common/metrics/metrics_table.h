#pragma once
// Reading a metrics CSV back (the files MetricsCsv writes): for summaries, progress lines
// and learning-curve pictures. Empty cells read as NaN.

#include <optional>
#include <string>
#include <vector>

#include "common/status.h"

namespace spirl::metrics {

// A metrics file's header and numeric rows.
struct MetricsTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;

  // Index of `column`, or nullopt.
  std::optional<size_t> Find(const std::string& column) const;
  // Every row's value in `column` (empty when the column is absent).
  std::vector<double> Column(const std::string& column) const;
};

// Errors: NotFound for a missing file; DataLoss naming the line for a row with the wrong
// number of cells or a non-numeric cell. A last line without its newline (a writer that was
// killed mid-row) is ignored.
StatusOr<MetricsTable> ReadMetricsCsv(const std::string& path);

}  // namespace spirl::metrics
