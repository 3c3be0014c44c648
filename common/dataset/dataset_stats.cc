#include "common/dataset/dataset_stats.h"

#include <algorithm>

#include "common/dataset/dataset_reader.h"

namespace spirl::dataset {

DatasetStatsAccumulator::DatasetStatsAccumulator(DatasetHeader header)
    : header_(std::move(header)),
      observation_(static_cast<size_t>(std::max(header_.obs_dim, 0))),
      action_(static_cast<size_t>(std::max(header_.action_dim, 0))) {}

void DatasetStatsAccumulator::Add(const Episode& episode) {
  const int length = episode.length();
  min_length_ = episodes_ == 0 ? length : std::min(min_length_, length);
  max_length_ = episodes_ == 0 ? length : std::max(max_length_, length);
  ++episodes_;
  steps_ += length;
  successes_ += episode.success ? 1 : 0;
  const size_t obs_dim = observation_.size();
  const size_t action_dim = action_.size();
  double episode_return = 0.0;
  for (int t = 0; t < length; ++t) {
    const float* obs = episode.observations.data() + static_cast<size_t>(t) * obs_dim;
    for (size_t d = 0; d < obs_dim; ++d) observation_[d].Add(obs[d]);
    const float* act = episode.actions.data() + static_cast<size_t>(t) * action_dim;
    for (size_t d = 0; d < action_dim; ++d) action_[d].Add(act[d]);
    reward_.Add(episode.rewards[static_cast<size_t>(t)]);
    episode_return += episode.rewards[static_cast<size_t>(t)];
  }
  return_.Add(episode_return);
}

DatasetStats DatasetStatsAccumulator::Finish() const {
  DatasetStats stats;
  stats.header = header_;
  stats.episodes = episodes_;
  stats.steps = steps_;
  stats.min_length = min_length_;
  stats.max_length = max_length_;
  if (episodes_ > 0) {
    stats.mean_length = static_cast<double>(steps_) / static_cast<double>(episodes_);
    stats.success_fraction = static_cast<double>(successes_) / static_cast<double>(episodes_);
  }
  for (const RunningStats& s : observation_) stats.observation.push_back(s.Summary());
  for (const RunningStats& s : action_) stats.action.push_back(s.Summary());
  stats.reward = reward_.Summary();
  stats.episode_return = return_.Summary();
  return stats;
}

StatusOr<DatasetStats> ScanDataset(const std::string& path) {
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<DatasetReader> reader, DatasetReader::Open(path));
  DatasetStatsAccumulator accumulator(reader->header());
  Episode episode;
  while (true) {
    SPIRL_ASSIGN_OR_RETURN(bool more, reader->Next(&episode));
    if (!more) break;
    accumulator.Add(episode);
  }
  return accumulator.Finish();
}

}  // namespace spirl::dataset
