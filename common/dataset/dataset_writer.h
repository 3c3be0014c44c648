#pragma once
// DatasetWriter: appends episodes to an offline dataset file (format in proto/dataset.proto).
//
// Crash safety: the writer writes to "<path>.partial" and only Close() fsyncs it and renames
// it to <path>. A collector that crashes, or a writer destroyed without Close(), leaves
// "<path>.partial" and never a file at <path> that looks complete; an existing <path> is
// replaced only by a successful Close(). Not thread-safe: one writer per file and thread.

#include <cstdint>
#include <memory>
#include <string>

#include "common/dataset/dataset_header.h"
#include "common/dataset/episode.h"
#include "common/io/record_file.h"
#include "common/status.h"
#include "proto/dataset.pb.h"

namespace spirl::dataset {

// Suffix of the file being written until Close() renames it.
inline constexpr char kPartialSuffix[] = ".partial";

// Writes one dataset file: the header, then episodes in Append order.
class DatasetWriter {
 public:
  // Validates `header` (ValidateDatasetHeader), creates "<path>.partial" and writes the
  // header with format_version = kDatasetFormatVersion.
  static StatusOr<std::unique_ptr<DatasetWriter>> Create(const std::string& path,
                                                         const DatasetHeader& header);
  ~DatasetWriter();  // without Close(): leaves "<path>.partial" (and logs a warning)
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  // Appends one episode. InvalidArgument "episode N: ..." (N = 0-based index the episode
  // would have had) when its sizes do not match the header or a value is NaN/Inf; such an
  // episode is not written and the writer stays usable. I/O errors are final.
  Status Append(const Episode& episode);

  // Flushes, fsyncs and renames "<path>.partial" to <path>, then fsyncs the directory.
  Status Close();

  const std::string& path() const { return path_; }
  const DatasetHeader& header() const { return header_; }
  int64_t episodes_written() const { return episodes_; }
  int64_t steps_written() const { return steps_; }
  uint64_t bytes_written() const { return records_ ? records_->bytes_written() : 0; }

 private:
  DatasetWriter(std::string path, DatasetHeader header,
                std::unique_ptr<io::RecordFileWriter> records);

  std::string path_;
  DatasetHeader header_;
  std::unique_ptr<io::RecordFileWriter> records_;  // null after Close()
  proto::EpisodeRecord record_;                    // reused between Append calls
  std::string payload_;
  int64_t episodes_ = 0;
  int64_t steps_ = 0;
};

}  // namespace spirl::dataset
