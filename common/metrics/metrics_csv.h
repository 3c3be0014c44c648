#pragma once
// MetricsCsv: appends rows of named numeric metrics to a CSV file in the run directory,
// flushing every row so nothing is lost on a crash. On resume, rows past the resumed step
// are dropped first, so the file reads as one uninterrupted run.

#include <cstdio>
#include <string>
#include <vector>

#include "common/status.h"

namespace spirl::metrics {

// One CSV file with a fixed header. Not thread-safe.
class MetricsCsv {
 public:
  // Creates (truncates) `path` and writes the header `columns`.
  static StatusOr<MetricsCsv> Create(const std::string& path, std::vector<std::string> columns);
  // Opens an existing file for appending after keeping only rows whose first column is
  // <= `keep_through` (the step a run resumes from). The header must equal `columns`.
  static StatusOr<MetricsCsv> Resume(const std::string& path, std::vector<std::string> columns,
                                     double keep_through);

  MetricsCsv(MetricsCsv&& other) noexcept;
  MetricsCsv& operator=(MetricsCsv&& other) noexcept;
  ~MetricsCsv();

  // values.size() must equal the column count (programmer error otherwise). NaN is written
  // as an empty cell.
  Status Append(const std::vector<double>& values);
  const std::vector<std::string>& columns() const { return columns_; }

 private:
  MetricsCsv(std::FILE* file, std::string path, std::vector<std::string> columns)
      : file_(file), path_(std::move(path)), columns_(std::move(columns)) {}
  std::FILE* file_ = nullptr;
  std::string path_;
  std::vector<std::string> columns_;
};

}  // namespace spirl::metrics
