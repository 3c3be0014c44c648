#pragma once
// DatasetReader: streams the episodes of a dataset file one at a time (never loading the
// whole file), so datasets larger than memory can be read for several epochs.
// Not thread-safe: one reader per thread.

#include <cstdint>
#include <memory>
#include <string>

#include "common/dataset/dataset_header.h"
#include "common/dataset/episode.h"
#include "common/io/record_file.h"
#include "common/status.h"
#include "proto/dataset.pb.h"

namespace spirl::dataset {

// Reads a file written by DatasetWriter. Corruption is reported as DataLoss naming the path
// and the byte offset of the bad record; every episode before it is still returned.
// Limitation: the format has no trailer, so a copy cut exactly at a record boundary reads as
// a shorter, valid dataset; DatasetWriter's ".partial" rename is what guarantees that a file
// at its final path is complete.
class DatasetReader {
 public:
  // Opens `path` and reads its header. Errors: NotFound (with a hint when only
  // "<path>.partial" exists, i.e. the writer never finished), DataLoss (bad magic, bad or
  // missing header record), InvalidArgument (unsupported format version, invalid header).
  static StatusOr<std::unique_ptr<DatasetReader>> Open(const std::string& path);

  const DatasetHeader& header() const { return header_; }
  const std::string& path() const { return records_->path(); }

  // Reads the next episode into `*episode` (reusing its capacity). Returns false at the clean
  // end of the file. DataLoss on a truncated, corrupt or inconsistent record ("truncated
  // record at byte N", "checksum mismatch at byte N", ...); the same error on later calls
  // until Rewind().
  StatusOr<bool> Next(Episode* episode);

  // Goes back to the first episode (for another epoch) and clears any error.
  Status Rewind();

  // Episodes returned by Next() since Open() or the last Rewind().
  int64_t episodes_read() const { return episodes_read_; }

 private:
  DatasetReader(std::unique_ptr<io::RecordFileReader> records, DatasetHeader header,
                uint64_t first_episode_offset)
      : records_(std::move(records)),
        header_(std::move(header)),
        first_episode_offset_(first_episode_offset) {}

  std::unique_ptr<io::RecordFileReader> records_;
  DatasetHeader header_;
  uint64_t first_episode_offset_ = 0;
  int64_t episodes_read_ = 0;
  std::string payload_;          // reused record buffer
  proto::EpisodeRecord record_;  // reused parse target
  Status error_;                 // sticky decode error
};

}  // namespace spirl::dataset
