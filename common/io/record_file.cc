#include "common/io/record_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "common/io/atomic_file.h"
#include "common/io/crc32c.h"
#include "common/io/errno_status.h"
#include "common/io/little_endian.h"

namespace spirl::io {
namespace {

constexpr size_t kWriteBufferBytes = 1 << 20;
constexpr size_t kReadBufferBytes = 1 << 20;

Status CheckMagic(std::string_view magic) {
  if (magic.size() != kRecordMagicBytes) {
    return InvalidArgumentError("record file magic must be 8 bytes, got " +
                                std::to_string(magic.size()));
  }
  return OkStatus();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// RecordFileWriter

StatusOr<std::unique_ptr<RecordFileWriter>> RecordFileWriter::Create(const std::string& path,
                                                                     std::string_view magic) {
  SPIRL_RETURN_IF_ERROR(CheckMagic(magic));
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return ErrnoError("create", path, errno);
  std::unique_ptr<RecordFileWriter> writer(new RecordFileWriter(path, fd));
  writer->buffer_.reserve(kWriteBufferBytes);
  writer->buffer_.append(magic);
  writer->bytes_written_ = magic.size();
  return writer;
}

RecordFileWriter::~RecordFileWriter() {
  if (fd_ >= 0) {
    (void)Flush();
    ::close(fd_);
  }
}

Status RecordFileWriter::Flush() {
  if (!error_.ok()) return error_;
  if (buffer_.empty()) return OkStatus();
  error_ = WriteAll(fd_, buffer_.data(), buffer_.size(), path_);
  buffer_.clear();
  return error_;
}

Status RecordFileWriter::Append(std::string_view payload) {
  if (fd_ < 0) return FailedPreconditionError(path_ + ": Append after Close");
  if (!error_.ok()) return error_;
  if (payload.size() > kMaxRecordPayloadBytes) {
    return ResourceExhaustedError(path_ + ": record of " + std::to_string(payload.size()) +
                                  " bytes exceeds the limit of " +
                                  std::to_string(kMaxRecordPayloadBytes) + " bytes");
  }
  AppendUint32LE(&buffer_, static_cast<uint32_t>(payload.size()));
  AppendUint32LE(&buffer_, Crc32c(payload));
  if (buffer_.size() + payload.size() > kWriteBufferBytes) {
    SPIRL_RETURN_IF_ERROR(Flush());
    if (payload.size() >= kWriteBufferBytes) {
      error_ = WriteAll(fd_, payload.data(), payload.size(), path_);
      SPIRL_RETURN_IF_ERROR(error_);
    } else {
      buffer_.append(payload);
    }
  } else {
    buffer_.append(payload);
  }
  bytes_written_ += kRecordHeaderBytes + payload.size();
  return OkStatus();
}

Status RecordFileWriter::Sync() {
  if (fd_ < 0) return FailedPreconditionError(path_ + ": Sync after Close");
  SPIRL_RETURN_IF_ERROR(Flush());
  if (::fsync(fd_) != 0) error_ = ErrnoError("fsync", path_, errno);
  return error_;
}

Status RecordFileWriter::SyncWritten() const {
  if (fd_ < 0) return FailedPreconditionError(path_ + ": SyncWritten after Close");
  if (::fdatasync(fd_) != 0) return ErrnoError("fdatasync", path_, errno);
  return OkStatus();
}

Status RecordFileWriter::Close() {
  if (fd_ < 0) return FailedPreconditionError(path_ + ": Close called twice");
  Status status = Sync();
  if (::close(fd_) != 0 && status.ok()) status = ErrnoError("close", path_, errno);
  fd_ = -1;
  return status;
}

// ---------------------------------------------------------------------------------------------
// RecordFileReader

StatusOr<std::unique_ptr<RecordFileReader>> RecordFileReader::Open(const std::string& path,
                                                                   std::string_view magic) {
  SPIRL_RETURN_IF_ERROR(CheckMagic(magic));
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return ErrnoError("open", path, errno);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    return ErrnoError("stat", path, err);
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    return InvalidArgumentError("open " + path + ": is a directory");
  }
  std::unique_ptr<RecordFileReader> reader(
      new RecordFileReader(path, fd, static_cast<uint64_t>(st.st_size)));
  char found[kRecordMagicBytes];
  SPIRL_ASSIGN_OR_RETURN(size_t got, reader->Read(found, sizeof(found)));
  if (got < sizeof(found) || std::memcmp(found, magic.data(), sizeof(found)) != 0) {
    return DataLossError(path + ": bad magic at byte 0 (expected \"" + std::string(magic) +
                         "\"): not a file of this kind, or truncated");
  }
  return reader;
}

RecordFileReader::~RecordFileReader() {
  if (fd_ >= 0) ::close(fd_);
}

StatusOr<size_t> RecordFileReader::Read(char* out, size_t n) {
  size_t done = 0;
  while (done < n) {
    if (buffer_pos_ == buffer_.size()) {
      const size_t want = n - done;
      if (want >= kReadBufferBytes) {  // large payloads bypass the buffer
        const ssize_t got = ::read(fd_, out + done, want);
        if (got < 0) {
          if (errno == EINTR) continue;
          return ErrnoError("read", path_, errno);
        }
        if (got == 0) break;
        done += static_cast<size_t>(got);
        offset_ += static_cast<uint64_t>(got);
        continue;
      }
      // Small files get a small buffer; resize() keeps the capacity between refills.
      buffer_.resize(static_cast<size_t>(std::min<uint64_t>(kReadBufferBytes, file_size_)) + 1);
      const ssize_t got = ::read(fd_, buffer_.data(), buffer_.size());
      if (got < 0) {
        buffer_.clear();
        buffer_pos_ = 0;
        if (errno == EINTR) continue;
        return ErrnoError("read", path_, errno);
      }
      buffer_.resize(static_cast<size_t>(got));
      buffer_pos_ = 0;
      if (got == 0) break;
    }
    const size_t take = std::min(n - done, buffer_.size() - buffer_pos_);
    std::memcpy(out + done, buffer_.data() + buffer_pos_, take);
    buffer_pos_ += take;
    done += take;
    offset_ += take;
  }
  return done;
}

StatusOr<bool> RecordFileReader::Next(std::string* payload) {
  if (!error_.ok()) return error_;
  record_offset_ = offset_;
  const std::string at = " at byte " + std::to_string(record_offset_);
  char header[kRecordHeaderBytes];
  SPIRL_ASSIGN_OR_RETURN(size_t got, Read(header, sizeof(header)));
  if (got == 0) return false;
  if (got < sizeof(header)) {
    error_ = DataLossError(path_ + ": truncated record" + at + ": only " + std::to_string(got) +
                           " of its 8 header bytes are present");
    return error_;
  }
  const uint32_t length = LoadUint32LE(header);
  const uint32_t expected_crc = LoadUint32LE(header + 4);
  if (length > kMaxRecordPayloadBytes) {
    error_ = DataLossError(path_ + ": record" + at + " claims " + std::to_string(length) +
                           " bytes, more than the limit of " +
                           std::to_string(kMaxRecordPayloadBytes) + " (corrupt length field)");
    return error_;
  }
  const uint64_t remaining = file_size_ > offset_ ? file_size_ - offset_ : 0;
  if (length > remaining) {
    error_ = DataLossError(path_ + ": truncated record" + at + ": its payload has " +
                           std::to_string(length) + " bytes but only " + std::to_string(remaining) +
                           " remain in the file");
    return error_;
  }
  payload->resize(length);
  SPIRL_ASSIGN_OR_RETURN(got, Read(payload->data(), length));
  if (got < length) {  // the file shrank while we read it
    error_ = DataLossError(path_ + ": truncated record" + at + ": read " + std::to_string(got) +
                           " of " + std::to_string(length) + " payload bytes");
    return error_;
  }
  const uint32_t actual_crc = Crc32c(*payload);
  if (actual_crc != expected_crc) {
    error_ = DataLossError(path_ + ": checksum mismatch" + at + " (record of " +
                           std::to_string(length) + " bytes)");
    return error_;
  }
  return true;
}

Status RecordFileReader::Seek(uint64_t offset) {
  if (::lseek(fd_, static_cast<off_t>(offset), SEEK_SET) < 0) {
    return ErrnoError("seek", path_, errno);
  }
  offset_ = offset;
  record_offset_ = offset;
  buffer_.clear();
  buffer_pos_ = 0;
  error_ = OkStatus();
  return OkStatus();
}

}  // namespace spirl::io
