#pragma once
// Conversions between the plain dataset structs and their protobuf records. Only the dataset
// reader and writer need these; other code uses Episode and DatasetHeader.

#include "common/dataset/dataset_header.h"
#include "common/dataset/episode.h"
#include "proto/dataset.pb.h"

namespace spirl::dataset {

void HeaderToProto(const DatasetHeader& header, proto::DatasetHeader* out);
DatasetHeader HeaderFromProto(const proto::DatasetHeader& header);

void EpisodeToProto(const Episode& episode, proto::EpisodeRecord* out);
// Copies the record into `*out`, reusing its vectors' capacity. Does not validate; the
// caller checks `record.length()` and sizes with ValidateEpisode.
void EpisodeFromProto(const proto::EpisodeRecord& record, Episode* out);

}  // namespace spirl::dataset
