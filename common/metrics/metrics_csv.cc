#include "common/metrics/metrics_csv.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "common/io/atomic_file.h"

namespace spirl::metrics {
namespace {

std::string JoinHeader(const std::vector<std::string>& columns) {
  std::string line;
  for (size_t i = 0; i < columns.size(); ++i) line += (i ? "," : "") + columns[i];
  return line;
}

Status Errno(const std::string& what, const std::string& path) {
  return InternalError(what + " " + path + ": " + std::strerror(errno));
}

}  // namespace

StatusOr<MetricsCsv> MetricsCsv::Create(const std::string& path, std::vector<std::string> columns) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return Errno("cannot create metrics file", path);
  std::fprintf(f, "%s\n", JoinHeader(columns).c_str());
  std::fflush(f);
  return MetricsCsv(f, path, std::move(columns));
}

StatusOr<MetricsCsv> MetricsCsv::Resume(const std::string& path, std::vector<std::string> columns,
                                        double keep_through) {
  std::ifstream in(path);
  if (!in) return Create(path, std::move(columns));
  std::string header;
  std::getline(in, header);
  if (header != JoinHeader(columns)) {
    return InvalidArgumentError("metrics file " + path + " has header '" + header +
                                "', expected '" + JoinHeader(columns) + "'");
  }
  std::string kept = header + "\n", line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    char* end = nullptr;
    const double first = std::strtod(line.c_str(), &end);
    if (end == line.c_str() || first > keep_through)
      continue;  // torn last line or past the resume point
    kept += line + "\n";
  }
  in.close();
  SPIRL_RETURN_IF_ERROR(io::WriteFileAtomically(path, kept));
  std::FILE* f = std::fopen(path.c_str(), "a");
  if (f == nullptr) return Errno("cannot append to metrics file", path);
  return MetricsCsv(f, path, std::move(columns));
}

MetricsCsv::MetricsCsv(MetricsCsv&& other) noexcept
    : file_(other.file_), path_(std::move(other.path_)), columns_(std::move(other.columns_)) {
  other.file_ = nullptr;
}

MetricsCsv& MetricsCsv::operator=(MetricsCsv&& other) noexcept {
  if (this != &other) {
    if (file_) std::fclose(file_);
    file_ = other.file_;
    path_ = std::move(other.path_);
    columns_ = std::move(other.columns_);
    other.file_ = nullptr;
  }
  return *this;
}

MetricsCsv::~MetricsCsv() {
  if (file_) std::fclose(file_);
}

Status MetricsCsv::Append(const std::vector<double>& values) {
  SPIRL_CHECK(values.size() == columns_.size(), "metrics row has the wrong number of values");
  std::ostringstream row;
  row.precision(7);
  for (size_t i = 0; i < values.size(); ++i) {
    if (i) row << ',';
    if (!std::isnan(values[i])) row << values[i];
  }
  row << '\n';
  const std::string text = row.str();
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size() || std::fflush(file_) != 0) {
    return Errno("cannot write metrics file", path_);
  }
  return OkStatus();
}

}  // namespace spirl::metrics
