#include "common/dataset/dataset_writer.h"

#include <spdlog/spdlog.h>

#include "common/dataset/dataset_codec.h"
#include "common/io/atomic_file.h"

namespace spirl::dataset {

DatasetWriter::DatasetWriter(std::string path, DatasetHeader header,
                             std::unique_ptr<io::RecordFileWriter> records)
    : path_(std::move(path)), header_(std::move(header)), records_(std::move(records)) {}

StatusOr<std::unique_ptr<DatasetWriter>> DatasetWriter::Create(const std::string& path,
                                                               const DatasetHeader& header) {
  SPIRL_RETURN_IF_ERROR(ValidateDatasetHeader(header).WithContext(path));
  DatasetHeader stored = header;
  stored.format_version = kDatasetFormatVersion;
  SPIRL_ASSIGN_OR_RETURN(auto records,
                         io::RecordFileWriter::Create(path + kPartialSuffix, kDatasetMagic));
  proto::DatasetHeader header_proto;
  HeaderToProto(stored, &header_proto);
  SPIRL_RETURN_IF_ERROR(records->Append(header_proto.SerializeAsString()));
  return std::unique_ptr<DatasetWriter>(
      new DatasetWriter(path, std::move(stored), std::move(records)));
}

DatasetWriter::~DatasetWriter() {
  if (records_ != nullptr) {
    spdlog::warn("dataset {} was not closed; its {} episodes stay in {}{} and {} is not written",
                 path_, episodes_, path_, kPartialSuffix, path_);
  }
}

Status DatasetWriter::Append(const Episode& episode) {
  if (records_ == nullptr) return FailedPreconditionError(path_ + ": Append after Close");
  Status valid = ValidateEpisode(episode, header_.obs_dim, header_.action_dim);
  if (!valid.ok()) {
    return valid.WithContext(path_ + ": episode " + std::to_string(episodes_));
  }
  EpisodeToProto(episode, &record_);
  payload_.clear();
  if (!record_.SerializeToString(&payload_)) {
    return InternalError(path_ + ": cannot serialise episode " + std::to_string(episodes_));
  }
  SPIRL_RETURN_IF_ERROR(
      records_->Append(payload_).WithContext("episode " + std::to_string(episodes_)));
  ++episodes_;
  steps_ += episode.length();
  return OkStatus();
}

Status DatasetWriter::Close() {
  if (records_ == nullptr) return FailedPreconditionError(path_ + ": Close called twice");
  Status status = records_->Close();
  records_.reset();
  SPIRL_RETURN_IF_ERROR(status);
  return io::RenameDurably(path_ + kPartialSuffix, path_);
}

}  // namespace spirl::dataset
