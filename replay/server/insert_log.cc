#include "replay/server/insert_log.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <filesystem>

#include "common/io/atomic_file.h"
#include "common/io/errno_status.h"
#include "common/io/little_endian.h"

namespace spirl::replay {
namespace {

constexpr char kSegmentPrefix[] = "inserts-";
constexpr char kSegmentSuffix[] = ".spirlwal";

void EncodeInto(const LoggedBatch& b, std::string* out) {
  out->clear();
  size_t bytes = 4 + b.client_id.size() + 8 * 3 + 4;
  for (const auto& t : b.transitions) bytes += 4 + t->size();
  out->reserve(bytes);
  io::AppendUint32LE(out, static_cast<uint32_t>(b.client_id.size()));
  out->append(b.client_id);
  io::AppendUint64LE(out, b.sequence);
  io::AppendUint64LE(out, b.env_steps);
  io::AppendUint64LE(out, b.newest_policy_version);
  io::AppendUint32LE(out, static_cast<uint32_t>(b.transitions.size()));
  for (const auto& t : b.transitions) {
    io::AppendUint32LE(out, static_cast<uint32_t>(t->size()));
    out->append(*t);
  }
}

}  // namespace

std::string EncodeLoggedBatch(const LoggedBatch& batch) {
  std::string out;
  EncodeInto(batch, &out);
  return out;
}

StatusOr<LoggedBatch> DecodeLoggedBatch(std::string_view bytes) {
  size_t pos = 0;
  auto take = [&](size_t n, const char* what) -> Status {
    if (bytes.size() - pos < n) {
      return DataLossError("insert log record of " + std::to_string(bytes.size()) +
                           " bytes ends before its " + what + " at byte " + std::to_string(pos));
    }
    return OkStatus();
  };
  LoggedBatch b;
  SPIRL_RETURN_IF_ERROR(take(4, "client id length"));
  const uint32_t id_bytes = io::LoadUint32LE(bytes.data() + pos);
  pos += 4;
  SPIRL_RETURN_IF_ERROR(take(id_bytes, "client id"));
  b.client_id.assign(bytes.substr(pos, id_bytes));
  pos += id_bytes;
  SPIRL_RETURN_IF_ERROR(take(8 * 3 + 4, "header"));
  b.sequence = io::LoadUint64LE(bytes.data() + pos);
  b.env_steps = io::LoadUint64LE(bytes.data() + pos + 8);
  b.newest_policy_version = io::LoadUint64LE(bytes.data() + pos + 16);
  const uint32_t count = io::LoadUint32LE(bytes.data() + pos + 24);
  pos += 28;
  if (count > (bytes.size() - pos) / 4) {
    return DataLossError("insert log record claims " + std::to_string(count) + " transitions in " +
                         std::to_string(bytes.size() - pos) + " bytes");
  }
  b.transitions.reserve(count);
  for (uint32_t i = 0; i < count; ++i) {
    SPIRL_RETURN_IF_ERROR(take(4, "transition length"));
    const uint32_t n = io::LoadUint32LE(bytes.data() + pos);
    pos += 4;
    SPIRL_RETURN_IF_ERROR(take(n, "transition"));
    b.transitions.push_back(std::make_shared<const std::string>(bytes.substr(pos, n)));
    pos += n;
  }
  if (pos != bytes.size()) {
    return DataLossError("insert log record has " + std::to_string(bytes.size() - pos) +
                         " trailing bytes");
  }
  return b;
}

std::string InsertLogSegmentPath(const std::string& dir, uint64_t segment) {
  return (std::filesystem::path(dir) / (kSegmentPrefix + std::to_string(segment) + kSegmentSuffix))
      .string();
}

std::vector<uint64_t> ListInsertLogSegments(const std::string& dir) {
  std::vector<uint64_t> segments;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return segments;
  const std::string_view prefix = kSegmentPrefix, suffix = kSegmentSuffix;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= prefix.size() + suffix.size() || !name.starts_with(prefix) ||
        !name.ends_with(suffix)) {
      continue;
    }
    const std::string_view digits =
        std::string_view(name).substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    uint64_t n = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
    if (error == std::errc() && end == digits.data() + digits.size() && n > 0)
      segments.push_back(n);
  }
  std::sort(segments.begin(), segments.end());
  return segments;
}

StatusOr<InsertLogReplay> ReplayInsertLog(const std::string& dir, uint64_t from_segment,
                                          const std::function<Status(LoggedBatch&&)>& visit) {
  InsertLogReplay summary;
  std::vector<uint64_t> segments = ListInsertLogSegments(dir);
  if (!segments.empty()) summary.last_segment = segments.back();
  std::erase_if(segments, [&](uint64_t s) { return s < from_segment; });
  for (size_t i = 0; i < segments.size(); ++i) {
    const bool newest = i + 1 == segments.size();
    const std::string path = InsertLogSegmentPath(dir, segments[i]);
    ++summary.segments;
    StatusOr<std::unique_ptr<io::RecordFileReader>> reader =
        io::RecordFileReader::Open(path, kInsertLogMagic);
    uint64_t cut = 0;  // where a torn newest segment is cut (0: intact)
    bool torn = false;
    if (!reader.ok()) {
      if (!newest || reader.status().code() != StatusCode::kDataLoss) {
        return reader.status().WithContext("insert log segment " + path);
      }
      torn = true;  // created, then killed before its magic reached the disk
    } else {
      std::string payload;
      while (true) {
        StatusOr<bool> next = (*reader)->Next(&payload);
        if (!next.ok()) {
          if (!newest) return next.status().WithContext("insert log segment " + path);
          torn = true;
          cut = (*reader)->record_offset();
          break;
        }
        if (!*next) break;
        StatusOr<LoggedBatch> batch = DecodeLoggedBatch(payload);
        if (!batch.ok()) {
          return batch.status().WithContext("insert log segment " + path + ", record at byte " +
                                            std::to_string((*reader)->record_offset()));
        }
        SPIRL_RETURN_IF_ERROR(visit(std::move(batch).value()));
        ++summary.batches;
      }
    }
    if (torn) {
      std::error_code ec;
      const uint64_t size = std::filesystem::file_size(path, ec);
      if (ec) return io::ErrnoError("stat", path, ec.value());
      summary.torn_tail_bytes += size - std::min(size, cut);
      if (cut == 0) {
        std::filesystem::remove(path, ec);
      } else {
        std::filesystem::resize_file(path, cut, ec);
      }
      if (ec) return io::ErrnoError(cut == 0 ? "remove" : "truncate", path, ec.value());
      spdlog::warn(
          "insert log {} ended in a torn record (a crash mid-append, never acknowledged): cut {} "
          "bytes at "
          "byte {}",
          path, size - std::min(size, cut), cut);
    }
  }
  return summary;
}

StatusOr<int> DeleteInsertLogSegmentsBefore(const std::string& dir, uint64_t segment) {
  int deleted = 0;
  for (const uint64_t s : ListInsertLogSegments(dir)) {
    if (s >= segment) break;
    const std::string path = InsertLogSegmentPath(dir, s);
    std::error_code ec;
    std::filesystem::remove(path, ec);
    if (ec) return io::ErrnoError("remove", path, ec.value());
    ++deleted;
  }
  return deleted;
}

StatusOr<std::unique_ptr<InsertLog>> InsertLog::Open(const std::string& dir, uint64_t segment) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return io::ErrnoError("create directory", dir, ec.value());
  SPIRL_ASSIGN_OR_RETURN(
      std::unique_ptr<io::RecordFileWriter> writer,
      io::RecordFileWriter::Create(InsertLogSegmentPath(dir, segment), kInsertLogMagic));
  SPIRL_RETURN_IF_ERROR(writer->Sync());  // the magic on disk: a segment is never empty
  SPIRL_RETURN_IF_ERROR(io::SyncParentDirectory(InsertLogSegmentPath(dir, segment)));
  return std::unique_ptr<InsertLog>(new InsertLog(dir, segment, std::move(writer)));
}

Status InsertLog::Append(const LoggedBatch& batch) {
  EncodeInto(batch, &scratch_);
  SPIRL_RETURN_IF_ERROR(writer_->Append(scratch_));
  ++appended_since_sync_;
  return OkStatus();
}

Status InsertLog::Sync() {
  if (appended_since_sync_ == 0) return OkStatus();
  SPIRL_RETURN_IF_ERROR(Write());
  return SyncWritten();
}

Status InsertLog::Write() {
  appended_since_sync_ = 0;
  return writer_->Flush();
}

Status InsertLog::SyncWritten() {
  const auto start = std::chrono::steady_clock::now();
  SPIRL_RETURN_IF_ERROR(writer_->SyncWritten());
  sync_micros_ += static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                            std::chrono::steady_clock::now() - start)
                                            .count());
  ++syncs_;
  return OkStatus();
}

StatusOr<uint64_t> InsertLog::Rotate() {
  SPIRL_RETURN_IF_ERROR(writer_->Close());
  appended_since_sync_ = 0;
  SPIRL_ASSIGN_OR_RETURN(writer_, io::RecordFileWriter::Create(
                                      InsertLogSegmentPath(dir_, segment_ + 1), kInsertLogMagic));
  SPIRL_RETURN_IF_ERROR(writer_->Sync());
  SPIRL_RETURN_IF_ERROR(io::SyncParentDirectory(InsertLogSegmentPath(dir_, segment_ + 1)));
  return ++segment_;
}

}  // namespace spirl::replay
