#pragma once
// SkillWindowDataset: the offline dataset as H-step windows for skill pretraining. Episodes
// are read once (streaming) into compact per-episode matrices of just the features the model
// needs (actions, prior inputs, closed-loop decoder states), split into train/validation by
// episode, and windows are drawn uniformly over all valid start steps.
// Immutable after Load: Sample() may be called from several threads with their own Rngs.

#include <string>
#include <vector>

#include "common/model/skill_model.h"
#include "common/nn/random.h"
#include "common/status.h"

namespace spirl::learner {

enum class Split { kTrain, kValidation };

// What to extract and how to split.
struct WindowDatasetOptions {
  int horizon = 10;
  std::vector<std::string> prior_parts;    // empty = every observation dimension
  std::vector<std::string> decoder_parts;  // closed loop only; empty = every dimension
  bool closed_loop = false;
  double validation_fraction = 0.1;
  uint64_t split_seed = 0;
};

// In-memory windows of one dataset file.
class SkillWindowDataset {
 public:
  // Reads `path`. Errors: the reader's (NotFound, DataLoss with byte offset), NotFound for a
  // requested observation part the dataset lacks, InvalidArgument when no episode is at
  // least `horizon` steps long or a split ends up empty.
  static StatusOr<SkillWindowDataset> Load(const std::string& path,
                                           const WindowDatasetOptions& options);

  // B windows drawn uniformly from `split`, laid out as the model expects.
  model::SkillBatch Sample(Split split, int batch_size, nn::Rng* rng) const;

  int action_dim() const { return action_dim_; }
  int prior_dim() const { return prior_dim_; }
  int decoder_state_dim() const { return decoder_state_dim_; }
  const std::string& domain() const { return domain_; }
  int64_t num_windows(Split split) const { return Windows(split).total; }
  int num_episodes(Split split) const { return static_cast<int>(Windows(split).episodes.size()); }
  // Mean training action: the trivial reconstruction baseline.
  const nn::Vector& mean_action() const { return mean_action_; }

 private:
  struct EpisodeFeatures {
    nn::Matrix actions;         // action_dim x T
    nn::Matrix prior_inputs;    // prior_dim x T
    nn::Matrix decoder_states;  // decoder_state_dim x T (closed loop), else empty
  };
  struct SplitWindows {
    std::vector<int> episodes;        // indices into episodes_
    std::vector<int64_t> cumulative;  // windows in episodes[0..i]
    int64_t total = 0;
  };
  const SplitWindows& Windows(Split split) const {
    return split == Split::kTrain ? train_ : validation_;
  }

  int horizon_ = 0;
  int action_dim_ = 0, prior_dim_ = 0, decoder_state_dim_ = 0;
  std::string domain_;
  std::vector<EpisodeFeatures> episodes_;
  SplitWindows train_, validation_;
  nn::Vector mean_action_;
};

}  // namespace spirl::learner
