#pragma once
// InsertLog: the replay's write-ahead log of stored insert batches, which is what lets an
// InsertAck mean "on disk". Segments <dir>/inserts-<N>.spirlwal (N = 1, 2, ...; framed
// records of common/io/record_file.h, magic "SPIRLWL1"), one record per stored batch:
// the client, its sequence, the batch's env steps and newest policy version, and the
// encoded transitions exactly as the table holds them.
// Group commit: Append buffers, Sync writes and fsyncs once for every batch appended since
// (the insert worker acks them all after it). Rotate starts segment N+1, so a checkpoint
// taken at that moment holds every batch of the segments before N+1, and once that
// checkpoint is on disk DeleteInsertLogSegmentsBefore(dir, N+1) drops them.
// Threading: an InsertLog is used by one thread (the insert worker), except SyncWritten,
// which one other thread (the replay's committer) may call while the owner keeps appending
// and writing, but never during Rotate. The free functions touch only files and may run on
// any thread.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/io/record_file.h"
#include "common/status.h"

namespace spirl::replay {

inline constexpr char kInsertLogMagic[] = "SPIRLWL1";

// One stored insert batch as the log holds it.
struct LoggedBatch {
  std::string client_id;
  uint64_t sequence = 0;
  uint64_t env_steps = 0;  // low-level steps of all its transitions
  uint64_t newest_policy_version = 0;
  std::vector<std::shared_ptr<const std::string>> transitions;  // transition records
};

std::string EncodeLoggedBatch(const LoggedBatch& batch);
// Errors: DataLoss naming what is short or inconsistent.
StatusOr<LoggedBatch> DecodeLoggedBatch(std::string_view bytes);

// "<dir>/inserts-<segment>.spirlwal".
std::string InsertLogSegmentPath(const std::string& dir, uint64_t segment);

// The segment numbers present in `dir`, ascending (none when `dir` does not exist).
std::vector<uint64_t> ListInsertLogSegments(const std::string& dir);

struct InsertLogReplay {
  uint64_t segments = 0;         // segment files read
  uint64_t batches = 0;          // records handed to the visitor
  uint64_t torn_tail_bytes = 0;  // bytes cut off the newest segment (a crash mid-append)
  uint64_t last_segment = 0;     // highest segment number seen (0: none)
};

// Reads every batch of the segments numbered >= `from_segment`, oldest first, and hands each
// to `visit` (which may refuse it with an error, stopping the replay). The newest segment may
// end in a torn or corrupt record (a crash during an append, never acknowledged since acks
// follow the sync): the file is truncated there and the bytes counted in torn_tail_bytes.
// A bad record in an older segment is DataLoss naming the file and byte offset.
StatusOr<InsertLogReplay> ReplayInsertLog(const std::string& dir, uint64_t from_segment,
                                          const std::function<Status(LoggedBatch&&)>& visit);

// Deletes the segments numbered below `segment`; returns how many. Errors name the file.
StatusOr<int> DeleteInsertLogSegmentsBefore(const std::string& dir, uint64_t segment);

class InsertLog {
 public:
  // Creates `dir` if needed and a new, empty segment `segment` in it (replacing a file of
  // that name). Errors: the file system's, naming the path.
  static StatusOr<std::unique_ptr<InsertLog>> Open(const std::string& dir, uint64_t segment);
  InsertLog(const InsertLog&) = delete;
  InsertLog& operator=(const InsertLog&) = delete;

  // Buffers one batch; it is durable only after the next Sync. After an I/O error every
  // later call fails with it.
  Status Append(const LoggedBatch& batch);
  // Writes what is buffered and fsyncs the segment: every batch appended so far is on disk.
  Status Sync();
  // The two halves of Sync, for a sync on another thread while the owner goes on appending:
  // Write hands what is buffered to the file (owner thread); SyncWritten makes what was
  // written durable (any one thread) and counts the sync.
  Status Write();
  Status SyncWritten();
  // Syncs and closes the current segment and starts the next; returns its number.
  StatusOr<uint64_t> Rotate();

  uint64_t segment() const { return segment_; }
  uint64_t syncs() const { return syncs_.load(); }
  uint64_t appended_since_sync() const { return appended_since_sync_; }
  // Cumulative time spent in syncs (microseconds), for stats and benchmarks.
  uint64_t sync_micros() const { return sync_micros_.load(); }

 private:
  InsertLog(std::string dir, uint64_t segment, std::unique_ptr<io::RecordFileWriter> writer)
      : dir_(std::move(dir)), segment_(segment), writer_(std::move(writer)) {}

  const std::string dir_;
  uint64_t segment_;
  std::unique_ptr<io::RecordFileWriter> writer_;
  std::string scratch_;  // the record being encoded, reused
  uint64_t appended_since_sync_ = 0;
  std::atomic<uint64_t> syncs_{0}, sync_micros_{0};
};

}  // namespace spirl::replay
