#pragma once
// ReplayCheckpoint: everything the replay server needs to resume, taken at one moment (the
// table's items, keys, priorities and rate-limiter counters, every client's last stored
// insert sequence, the env spec and the server's counters), and its file format
// (<run_dir>/replay/checkpoint.spirlrb). File layout, little-endian:
//   [8-byte magic "SPIRLRB\0"][u32 format version][u32 CRC32C of body][u64 body bytes][body]
// A file with another magic, version, length or checksum is refused as DataLoss naming the
// file; a missing file means a fresh start.
// Threading: plain data and free functions; encode and write on any thread.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "common/status.h"
#include "proto/service.pb.h"
#include "replay/table/table_snapshot.h"

namespace spirl::replay {

inline constexpr char kReplayCheckpointMagic[8] = {'S', 'P', 'I', 'R', 'L', 'R', 'B', '\0'};
// Version 2 added log_segment; version 1 files still load (log_segment 0: no insert log).
inline constexpr uint32_t kReplayCheckpointVersion = 2;
inline constexpr char kReplayCheckpointFile[] = "checkpoint.spirlrb";

struct ReplayCheckpoint {
  TableSnapshot table;
  std::map<std::string, uint64_t> last_sequence;  // client_id -> highest stored sequence
  std::optional<proto::EnvSpec> env;              // unset until an actor or learner fixed it
  uint64_t inserted_transitions = 0;
  uint64_t inserted_env_steps = 0;
  uint64_t duplicates_dropped = 0;
  double max_priority = 1.0;  // priority given to new items
  // The insert log (insert_log.h) segment the next batch went to: every batch of the
  // segments before it is in this checkpoint; the segments from it on are replayed on start.
  uint64_t log_segment = 0;
};

std::string EncodeReplayCheckpoint(const ReplayCheckpoint& checkpoint);

// Errors: DataLoss for a wrong magic, version, length or checksum, or a body that does not
// parse.
StatusOr<ReplayCheckpoint> DecodeReplayCheckpoint(std::string_view bytes);

// Encodes and writes `checkpoint` to `path` atomically (io::WriteFileAtomically).
Status WriteReplayCheckpoint(const std::string& path, const ReplayCheckpoint& checkpoint);

// nullopt when `path` does not exist; DecodeReplayCheckpoint's errors (and I/O errors)
// prefixed with the path otherwise.
StatusOr<std::optional<ReplayCheckpoint>> ReadReplayCheckpoint(const std::string& path);

}  // namespace spirl::replay
