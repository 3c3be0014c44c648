#include "common/dataset/dataset_reader.h"

#include <sys/stat.h>

#include "common/dataset/dataset_codec.h"
#include "common/dataset/dataset_writer.h"

namespace spirl::dataset {
namespace {

bool FileExists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

}  // namespace

StatusOr<std::unique_ptr<DatasetReader>> DatasetReader::Open(const std::string& path) {
  auto records = io::RecordFileReader::Open(path, kDatasetMagic);
  if (!records.ok()) {
    if (records.status().code() == StatusCode::kNotFound && FileExists(path + kPartialSuffix)) {
      return NotFoundError(records.status().message() + " (but " + path + kPartialSuffix +
                           " exists: the dataset writer did not finish, e.g. it crashed)");
    }
    return records.status();
  }
  std::unique_ptr<io::RecordFileReader> reader = std::move(records).value();
  std::string payload;
  SPIRL_ASSIGN_OR_RETURN(bool has_header, reader->Next(&payload));
  const std::string at = " at byte " + std::to_string(reader->record_offset());
  if (!has_header) {
    return DataLossError(path + ": missing header record" + at + " (file holds only the magic)");
  }
  proto::DatasetHeader header_proto;
  if (!header_proto.ParseFromString(payload)) {
    return DataLossError(path + ": header record" + at + " does not parse");
  }
  if (header_proto.format_version() != kDatasetFormatVersion) {
    return InvalidArgumentError(path + ": unsupported dataset format version " +
                                std::to_string(header_proto.format_version()) +
                                " (this build reads version " +
                                std::to_string(kDatasetFormatVersion) + ")");
  }
  DatasetHeader header = HeaderFromProto(header_proto);
  SPIRL_RETURN_IF_ERROR(ValidateDatasetHeader(header).WithContext(path));
  const uint64_t first = reader->next_offset();
  return std::unique_ptr<DatasetReader>(
      new DatasetReader(std::move(reader), std::move(header), first));
}

StatusOr<bool> DatasetReader::Next(Episode* episode) {
  if (!error_.ok()) return error_;
  SPIRL_ASSIGN_OR_RETURN(bool more, records_->Next(&payload_));
  if (!more) return false;
  const std::string where = path() + ": episode " + std::to_string(episodes_read_) +
                            " record at byte " + std::to_string(records_->record_offset());
  if (!record_.ParseFromString(payload_)) {
    error_ = DataLossError(where + " does not parse");
    return error_;
  }
  EpisodeFromProto(record_, episode);
  if (static_cast<int64_t>(record_.length()) != episode->length()) {
    error_ = DataLossError(where + ": length field says " + std::to_string(record_.length()) +
                           " but it holds " + std::to_string(episode->length()) + " rewards");
    return error_;
  }
  Status valid = ValidateEpisode(*episode, header_.obs_dim, header_.action_dim);
  if (!valid.ok()) {
    error_ = DataLossError(where + ": " + valid.message());
    return error_;
  }
  ++episodes_read_;
  return true;
}

Status DatasetReader::Rewind() {
  error_ = OkStatus();
  episodes_read_ = 0;
  return records_->Seek(first_episode_offset_);
}

}  // namespace spirl::dataset
