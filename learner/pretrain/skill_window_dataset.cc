#include "learner/pretrain/skill_window_dataset.h"

#include <algorithm>

#include "common/dataset/dataset_reader.h"
#include "common/obs/obs_spec.h"

namespace spirl::learner {
namespace {

ObsSpec SpecOf(const dataset::DatasetHeader& header) {
  ObsSpec spec;
  if (header.obs_parts.empty()) {
    spec.Add("obs", header.obs_dim);
    return spec;
  }
  for (const dataset::ObsPart& part : header.obs_parts) spec.Add(part.name, part.size);
  return spec;
}

// Copies the selected parts of every step's observation into columns of a matrix.
nn::Matrix SelectColumns(const dataset::Episode& episode, int obs_dim,
                         const ObsSelector& selector) {
  nn::Matrix out(selector.dim(), episode.length());
  for (int t = 0; t < episode.length(); ++t) {
    selector.Apply(episode.observation(t, obs_dim),
                   std::span<float>(out.col(t).data(), selector.dim()));
  }
  return out;
}

}  // namespace

StatusOr<SkillWindowDataset> SkillWindowDataset::Load(const std::string& path,
                                                      const WindowDatasetOptions& options) {
  SPIRL_CHECK(options.horizon > 0, "horizon must be positive");
  SPIRL_ASSIGN_OR_RETURN(auto reader, dataset::DatasetReader::Open(path));
  const dataset::DatasetHeader& header = reader->header();
  // Parts are contiguous and in order in files written by `spirl collect`; the selector's
  // offsets are recomputed from sizes, so check that assumption instead of trusting it.
  int expected_offset = 0;
  for (const dataset::ObsPart& part : header.obs_parts) {
    if (part.offset != expected_offset) {
      return InvalidArgumentError(path + ": observation part '" + part.name +
                                  "' is not contiguous with the previous one");
    }
    expected_offset += part.size;
  }
  const ObsSpec spec = SpecOf(header);
  auto prior_selector = ObsSelector::Create(spec, options.prior_parts);
  if (!prior_selector.ok()) return prior_selector.status().WithContext(path + ": prior_obs_parts");
  auto decoder_selector = ObsSelector::Create(spec, options.decoder_parts);
  if (!decoder_selector.ok())
    return decoder_selector.status().WithContext(path + ": decoder_obs_parts");

  SkillWindowDataset data;
  data.horizon_ = options.horizon;
  data.action_dim_ = header.action_dim;
  data.domain_ = header.domain;
  data.prior_dim_ = prior_selector->dim();
  data.decoder_state_dim_ = options.closed_loop ? decoder_selector->dim() : 0;

  nn::Rng split_rng(options.split_seed);
  nn::Vector action_sum = nn::Vector::Zero(header.action_dim);
  int64_t action_count = 0;
  dataset::Episode episode;
  int64_t index = 0;
  while (true) {
    SPIRL_ASSIGN_OR_RETURN(bool more, reader->Next(&episode));
    if (!more) break;
    const bool validation =
        split_rng.Fork(static_cast<uint64_t>(index++)).Uniform01() < options.validation_fraction;
    if (episode.length() < options.horizon) continue;
    EpisodeFeatures f;
    f.actions =
        Eigen::Map<const nn::Matrix>(episode.actions.data(), header.action_dim, episode.length());
    f.prior_inputs = SelectColumns(episode, header.obs_dim, *prior_selector);
    if (options.closed_loop)
      f.decoder_states = SelectColumns(episode, header.obs_dim, *decoder_selector);
    SplitWindows& split = validation ? data.validation_ : data.train_;
    const int64_t windows = episode.length() - options.horizon + 1;
    split.episodes.push_back(static_cast<int>(data.episodes_.size()));
    split.total += windows;
    split.cumulative.push_back(split.total);
    if (!validation) {
      action_sum += f.actions.rowwise().sum();
      action_count += episode.length();
    }
    data.episodes_.push_back(std::move(f));
  }
  if (data.episodes_.empty()) {
    return InvalidArgumentError(
        path + ": no episode has at least horizon = " + std::to_string(options.horizon) + " steps");
  }
  if (data.train_.total == 0) return InvalidArgumentError(path + ": the training split is empty");
  if (options.validation_fraction > 0 && data.validation_.total == 0) {
    return InvalidArgumentError(
        path + ": the validation split is empty (too few episodes for validation_fraction " +
        std::to_string(options.validation_fraction) + ")");
  }
  data.mean_action_ = action_sum / static_cast<float>(action_count);
  return data;
}

model::SkillBatch SkillWindowDataset::Sample(Split split, int batch_size, nn::Rng* rng) const {
  const SplitWindows& w = Windows(split);
  SPIRL_CHECK(w.total > 0, "sampling from an empty split");
  model::SkillBatch batch;
  batch.actions.assign(horizon_, nn::Matrix(action_dim_, batch_size));
  if (decoder_state_dim_ > 0)
    batch.decoder_states.assign(horizon_, nn::Matrix(decoder_state_dim_, batch_size));
  batch.prior_input.resize(prior_dim_, batch_size);
  for (int b = 0; b < batch_size; ++b) {
    const int64_t window = static_cast<int64_t>(rng->Uniform01() * static_cast<double>(w.total));
    const size_t slot =
        std::upper_bound(w.cumulative.begin(), w.cumulative.end(), window) - w.cumulative.begin();
    const int64_t before = slot == 0 ? 0 : w.cumulative[slot - 1];
    const int start = static_cast<int>(window - before);
    const EpisodeFeatures& e = episodes_[w.episodes[slot]];
    for (int t = 0; t < horizon_; ++t) {
      batch.actions[t].col(b) = e.actions.col(start + t);
      if (decoder_state_dim_ > 0) batch.decoder_states[t].col(b) = e.decoder_states.col(start + t);
    }
    batch.prior_input.col(b) = e.prior_inputs.col(start);
  }
  return batch;
}

}  // namespace spirl::learner
