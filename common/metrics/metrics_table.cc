#include "common/metrics/metrics_table.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "common/io/atomic_file.h"

namespace spirl::metrics {
namespace {

std::vector<std::string> SplitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

}  // namespace

std::optional<size_t> MetricsTable::Find(const std::string& column) const {
  for (size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == column) return i;
  }
  return std::nullopt;
}

std::vector<double> MetricsTable::Column(const std::string& column) const {
  std::vector<double> out;
  const auto index = Find(column);
  if (!index) return out;
  for (const auto& row : rows) out.push_back(row[*index]);
  return out;
}

StatusOr<MetricsTable> ReadMetricsCsv(const std::string& path) {
  SPIRL_ASSIGN_OR_RETURN(std::string text, io::ReadFile(path));
  MetricsTable table;
  size_t start = 0;
  int line_number = 0;
  while (start < text.size()) {
    const size_t end = text.find('\n', start);
    if (end == std::string::npos) break;  // a partial last row
    std::string line = text.substr(start, end - start);
    start = end + 1;
    ++line_number;
    if (line_number == 1) {
      table.columns = SplitCells(line);
      continue;
    }
    std::vector<std::string> cells = SplitCells(line);
    if (cells.size() != table.columns.size()) {
      return DataLossError(path + ":" + std::to_string(line_number) + ": " +
                           std::to_string(cells.size()) + " cells, the header has " +
                           std::to_string(table.columns.size()));
    }
    std::vector<double> row;
    for (const std::string& c : cells) {
      if (c.empty()) {
        row.push_back(std::nan(""));
        continue;
      }
      char* parsed_end = nullptr;
      const double v = std::strtod(c.c_str(), &parsed_end);
      if (parsed_end == c.c_str() || *parsed_end != '\0') {
        return DataLossError(path + ":" + std::to_string(line_number) + ": '" + c +
                             "' is not a number");
      }
      row.push_back(v);
    }
    table.rows.push_back(std::move(row));
  }
  if (table.columns.empty()) return DataLossError(path + ": no header line");
  return table;
}

}  // namespace spirl::metrics
