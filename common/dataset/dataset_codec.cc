#include "common/dataset/dataset_codec.h"

namespace spirl::dataset {
namespace {

template <typename Field>
void CopyToProto(const std::vector<float>& from, Field* to) {
  to->Clear();
  to->Reserve(static_cast<int>(from.size()));
  to->Add(from.begin(), from.end());
}

template <typename Field>
void CopyFromProto(const Field& from, std::vector<float>* to) {
  to->assign(from.begin(), from.end());
}

}  // namespace

void HeaderToProto(const DatasetHeader& header, proto::DatasetHeader* out) {
  out->Clear();
  out->set_format_version(header.format_version);
  out->set_domain(header.domain);
  out->set_obs_dim(static_cast<uint32_t>(header.obs_dim));
  out->set_action_dim(static_cast<uint32_t>(header.action_dim));
  for (const ObsPart& part : header.obs_parts) {
    proto::ObsPart* p = out->add_obs_parts();
    p->set_name(part.name);
    p->set_offset(static_cast<uint32_t>(part.offset));
    p->set_size(static_cast<uint32_t>(part.size));
  }
  out->set_generator(header.generator);
}

DatasetHeader HeaderFromProto(const proto::DatasetHeader& header) {
  DatasetHeader out;
  out.format_version = header.format_version();
  out.domain = header.domain();
  // Values above INT32_MAX turn negative here and fail ValidateDatasetHeader.
  out.obs_dim = static_cast<int>(header.obs_dim());
  out.action_dim = static_cast<int>(header.action_dim());
  for (const proto::ObsPart& p : header.obs_parts()) {
    out.obs_parts.push_back(
        ObsPart{p.name(), static_cast<int>(p.offset()), static_cast<int>(p.size())});
  }
  out.generator = header.generator();
  return out;
}

void EpisodeToProto(const Episode& episode, proto::EpisodeRecord* out) {
  out->set_layout_id(episode.layout_id);
  out->set_seed(episode.seed);
  out->set_success(episode.success);
  out->set_length(static_cast<uint32_t>(episode.length()));
  CopyToProto(episode.observations, out->mutable_observations());
  CopyToProto(episode.actions, out->mutable_actions());
  CopyToProto(episode.rewards, out->mutable_rewards());
}

void EpisodeFromProto(const proto::EpisodeRecord& record, Episode* out) {
  out->layout_id = record.layout_id();
  out->seed = record.seed();
  out->success = record.success();
  CopyFromProto(record.observations(), &out->observations);
  CopyFromProto(record.actions(), &out->actions);
  CopyFromProto(record.rewards(), &out->rewards);
}

}  // namespace spirl::dataset
