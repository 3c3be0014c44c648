#pragma once
// Framed record files: an 8-byte magic, then records [uint32 payload length][uint32 CRC32C of
// payload][payload] (little-endian). Readers stream record by record, never loading the whole
// file, and report corruption as DataLoss naming the byte offset of the bad record.
// Neither class is thread-safe; use one per thread.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "common/status.h"

namespace spirl::io {

inline constexpr size_t kRecordMagicBytes = 8;
inline constexpr size_t kRecordHeaderBytes = 8;  // payload length + CRC32C
// Upper bound on one payload, so a corrupt length field can never allocate unbounded memory.
inline constexpr uint32_t kMaxRecordPayloadBytes = 256u << 20;

// Appends framed records to a new file (truncating any old one), buffering writes.
class RecordFileWriter {
 public:
  // Creates `path` and writes `magic` (exactly 8 bytes).
  static StatusOr<std::unique_ptr<RecordFileWriter>> Create(const std::string& path,
                                                            std::string_view magic);
  ~RecordFileWriter();  // closes the file without syncing if Close() was not called
  RecordFileWriter(const RecordFileWriter&) = delete;
  RecordFileWriter& operator=(const RecordFileWriter&) = delete;

  // Appends one record. ResourceExhausted if payload exceeds kMaxRecordPayloadBytes. After an
  // I/O error every later call fails with that error.
  Status Append(std::string_view payload);
  // Writes buffered records and fsyncs the file.
  Status Sync();
  // Writes buffered records to the file (no sync).
  Status Flush();
  // fdatasyncs what Flush wrote. The one call another thread may make while this writer
  // keeps appending (never while it closes); it leaves the writer's error state alone.
  Status SyncWritten() const;
  // Sync() and close; later calls fail with FailedPrecondition.
  Status Close();

  const std::string& path() const { return path_; }
  uint64_t bytes_written() const { return bytes_written_; }  // including buffered bytes

 private:
  RecordFileWriter(std::string path, int fd) : path_(std::move(path)), fd_(fd) {}

  std::string path_;
  int fd_ = -1;
  std::string buffer_;
  uint64_t bytes_written_ = 0;
  Status error_;  // sticky I/O error
};

// Reads framed records in order from a file, with a bounded buffer.
class RecordFileReader {
 public:
  // Opens `path` and checks that it starts with `magic` (8 bytes). DataLoss on a short file
  // or a different magic.
  static StatusOr<std::unique_ptr<RecordFileReader>> Open(const std::string& path,
                                                          std::string_view magic);
  ~RecordFileReader();
  RecordFileReader(const RecordFileReader&) = delete;
  RecordFileReader& operator=(const RecordFileReader&) = delete;

  // Reads the next payload into `*payload`. Returns false at a clean end of file (right
  // after a complete record). Returns DataLoss "truncated record at byte N", "checksum
  // mismatch at byte N" or "record at byte N claims L bytes ..." for a bad record, where N is
  // the offset of the record's length field; the same error again on every later call until
  // Seek().
  StatusOr<bool> Next(std::string* payload);

  // Moves to a record boundary, e.g. a value of next_offset() saved earlier; clears errors.
  Status Seek(uint64_t offset);

  const std::string& path() const { return path_; }
  uint64_t file_size() const { return file_size_; }
  // Offset of the record most recently returned by Next() (or of the bad one after an error).
  uint64_t record_offset() const { return record_offset_; }
  // Offset where the next record starts.
  uint64_t next_offset() const { return offset_; }

 private:
  RecordFileReader(std::string path, int fd, uint64_t size)
      : path_(std::move(path)), fd_(fd), file_size_(size) {}
  // Reads exactly n bytes at the current offset; returns how many were available.
  StatusOr<size_t> Read(char* out, size_t n);

  std::string path_;
  int fd_ = -1;
  uint64_t file_size_ = 0;
  uint64_t offset_ = 0;         // logical read position
  uint64_t record_offset_ = 0;  // start of the last record looked at
  std::string buffer_;
  size_t buffer_pos_ = 0;
  Status error_;  // sticky data error
};

}  // namespace spirl::io
