#include "replay/server/replay_checkpoint.h"

#include <bit>
#include <cstring>
#include <memory>

#include "common/io/atomic_file.h"
#include "common/io/crc32c.h"
#include "common/io/little_endian.h"

namespace spirl::replay {
namespace {

constexpr size_t kFileHeaderBytes = 8 + 4 + 4 + 8;

void AppendDouble(std::string* out, double v) {
  io::AppendUint64LE(out, std::bit_cast<uint64_t>(v));
}

void AppendBytes(std::string* out, std::string_view bytes) {
  io::AppendUint32LE(out, static_cast<uint32_t>(bytes.size()));
  out->append(bytes);
}

// Bounds-checked reads from the body; the first failure sticks and names the offset.
class BodyReader {
 public:
  explicit BodyReader(std::string_view body) : body_(body) {}

  uint32_t U32() { return Take(4) ? io::LoadUint32LE(body_.data() + pos_ - 4) : 0; }
  uint64_t U64() { return Take(8) ? io::LoadUint64LE(body_.data() + pos_ - 8) : 0; }
  int64_t I64() { return static_cast<int64_t>(U64()); }
  double F64() { return std::bit_cast<double>(U64()); }
  std::string_view Bytes() {
    const uint32_t n = U32();
    if (!Take(n)) return {};
    return body_.substr(pos_ - n, n);
  }
  // A count of elements each at least `min_bytes` long, refused if the body cannot hold them.
  uint64_t Count(size_t min_bytes) {
    const uint64_t n = U64();
    if (ok_ && n > (body_.size() - pos_) / min_bytes) Fail("a count of " + std::to_string(n));
    return ok_ ? n : 0;
  }
  bool ok() const { return ok_; }
  bool at_end() const { return pos_ == body_.size(); }
  const std::string& error() const { return error_; }

 private:
  bool Take(size_t n) {
    if (!ok_) return false;
    if (body_.size() - pos_ < n) {
      Fail(std::to_string(n) + " bytes");
      return false;
    }
    pos_ += n;
    return true;
  }
  void Fail(const std::string& what) {
    if (!ok_) return;
    ok_ = false;
    error_ = "body ends before " + what + " at byte " + std::to_string(pos_);
  }

  std::string_view body_;
  size_t pos_ = 0;
  bool ok_ = true;
  std::string error_;
};

}  // namespace

std::string EncodeReplayCheckpoint(const ReplayCheckpoint& c) {
  std::string body;
  size_t payload_bytes = 0;
  for (const auto& item : c.table.items) payload_bytes += item.payload->size() + 32;
  body.reserve(payload_bytes + 256 + 64 * c.last_sequence.size());
  io::AppendUint32LE(&body, c.env.has_value() ? 1 : 0);
  io::AppendUint32LE(&body, c.env ? c.env->obs_dim() : 0);
  io::AppendUint32LE(&body, c.env ? c.env->action_dim() : 0);
  io::AppendUint32LE(&body, c.env ? c.env->horizon() : 0);
  io::AppendUint64LE(&body, c.inserted_transitions);
  io::AppendUint64LE(&body, c.inserted_env_steps);
  io::AppendUint64LE(&body, c.duplicates_dropped);
  AppendDouble(&body, c.max_priority);
  io::AppendUint64LE(&body, c.table.next_key);
  io::AppendUint64LE(&body, static_cast<uint64_t>(c.table.inserts));
  io::AppendUint64LE(&body, static_cast<uint64_t>(c.table.samples));
  io::AppendUint64LE(&body, static_cast<uint64_t>(c.table.evictions));
  io::AppendUint64LE(&body, static_cast<uint64_t>(c.table.updates));
  io::AppendUint64LE(&body, c.last_sequence.size());
  for (const auto& [client, sequence] : c.last_sequence) {
    AppendBytes(&body, client);
    io::AppendUint64LE(&body, sequence);
  }
  io::AppendUint64LE(&body, c.table.items.size());
  for (const auto& item : c.table.items) {
    io::AppendUint64LE(&body, item.key);
    AppendDouble(&body, item.priority);
    io::AppendUint64LE(&body, static_cast<uint64_t>(item.times_sampled));
    AppendBytes(&body, *item.payload);
  }
  io::AppendUint64LE(&body, c.log_segment);
  std::string file(kReplayCheckpointMagic, sizeof(kReplayCheckpointMagic));
  file.reserve(kFileHeaderBytes + body.size());
  io::AppendUint32LE(&file, kReplayCheckpointVersion);
  io::AppendUint32LE(&file, io::Crc32c(body));
  io::AppendUint64LE(&file, body.size());
  file.append(body);
  return file;
}

StatusOr<ReplayCheckpoint> DecodeReplayCheckpoint(std::string_view bytes) {
  if (bytes.size() < kFileHeaderBytes) {
    return DataLossError("replay checkpoint is truncated: " + std::to_string(bytes.size()) +
                         " bytes, shorter than its header");
  }
  if (std::memcmp(bytes.data(), kReplayCheckpointMagic, sizeof(kReplayCheckpointMagic)) != 0) {
    return DataLossError("not a replay checkpoint (wrong magic)");
  }
  const uint32_t version = io::LoadUint32LE(bytes.data() + 8);
  if (version != 1 && version != kReplayCheckpointVersion) {
    return DataLossError("replay checkpoint format version " + std::to_string(version) +
                         ", this build reads " + std::to_string(kReplayCheckpointVersion));
  }
  const uint32_t crc = io::LoadUint32LE(bytes.data() + 12);
  const uint64_t body_bytes = io::LoadUint64LE(bytes.data() + 16);
  if (body_bytes != bytes.size() - kFileHeaderBytes) {
    return DataLossError("replay checkpoint is truncated or padded: header says " +
                         std::to_string(body_bytes) + " body bytes, file has " +
                         std::to_string(bytes.size() - kFileHeaderBytes));
  }
  const std::string_view body = bytes.substr(kFileHeaderBytes);
  if (io::Crc32c(body) != crc)
    return DataLossError("replay checkpoint checksum mismatch (corrupt file)");

  BodyReader r(body);
  ReplayCheckpoint c;
  const bool has_env = r.U32() != 0;
  proto::EnvSpec env;
  env.set_obs_dim(r.U32());
  env.set_action_dim(r.U32());
  env.set_horizon(r.U32());
  if (has_env) c.env = env;
  c.inserted_transitions = r.U64();
  c.inserted_env_steps = r.U64();
  c.duplicates_dropped = r.U64();
  c.max_priority = r.F64();
  c.table.next_key = r.U64();
  c.table.inserts = r.I64();
  c.table.samples = r.I64();
  c.table.evictions = r.I64();
  c.table.updates = r.I64();
  const uint64_t clients = r.Count(12);
  for (uint64_t i = 0; i < clients && r.ok(); ++i) {
    std::string client(r.Bytes());
    c.last_sequence[client] = r.U64();
  }
  const uint64_t items = r.Count(28);
  c.table.items.reserve(items);
  for (uint64_t i = 0; i < items && r.ok(); ++i) {
    TableSnapshot::Item item;
    item.key = r.U64();
    item.priority = r.F64();
    item.times_sampled = r.I64();
    item.payload = std::make_shared<const std::string>(r.Bytes());
    c.table.items.push_back(std::move(item));
  }
  if (version >= 2) c.log_segment = r.U64();
  if (!r.ok()) return DataLossError("replay checkpoint body is malformed: " + r.error());
  if (!r.at_end()) return DataLossError("replay checkpoint body has trailing bytes");
  return c;
}

Status WriteReplayCheckpoint(const std::string& path, const ReplayCheckpoint& checkpoint) {
  return io::WriteFileAtomically(path, EncodeReplayCheckpoint(checkpoint));
}

StatusOr<std::optional<ReplayCheckpoint>> ReadReplayCheckpoint(const std::string& path) {
  StatusOr<std::string> bytes = io::ReadFile(path);
  if (!bytes.ok()) {
    if (bytes.status().code() == StatusCode::kNotFound) return std::optional<ReplayCheckpoint>();
    return bytes.status().WithContext(path);
  }
  StatusOr<ReplayCheckpoint> decoded = DecodeReplayCheckpoint(*bytes);
  if (!decoded.ok()) return decoded.status().WithContext(path);
  return std::optional<ReplayCheckpoint>(std::move(decoded).value());
}

}  // namespace spirl::replay
