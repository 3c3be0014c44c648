#pragma once
// PolicyEvaluation: a trained policy measured over many fixed-seed episodes, what
// `spirl evaluate` prints. Training runs evaluate a handful of episodes per point
// (eval_episodes); this measures one policy with as many as asked and reports each mode's
// means with their standard errors and, for domains with an episode score (stacked blocks,
// kitchen subtasks), how many episodes reached each score.
// Episode seeds are a pure function of (seed, episode, mode), disjoint from the training
// and evaluation seeds of `spirl train`, so two runs are compared on the same episodes.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "common/status.h"
#include "envs/episode_runner.h"
#include "train/trained_policy.h"

namespace spirl::train {

// One mode's episodes and their summary.
struct ModeEvaluation {
  bool stochastic = false;
  std::vector<envs::EpisodeResult> episodes;
  double success_rate = 0.0, success_stderr = 0.0;
  double mean_return = 0.0, return_stderr = 0.0;
  double mean_score = 0.0, score_stderr = 0.0;
  std::map<long, int> score_counts;  // rounded score -> episodes (empty without a score)
};

struct EvaluationOptions {
  int episodes = 50;  // per mode
  uint64_t seed = 0;
  bool deterministic = true;  // evaluate the policy's mean
  bool stochastic = true;     // ... and its samples
  // Seed of episode `e` of a mode; default EvaluationEpisodeSeed(seed, e, stochastic).
  std::function<uint64_t(int e, bool stochastic)> episode_seed;
};

// The default episode seeds: distinct per (seed, episode, mode).
uint64_t EvaluationEpisodeSeed(uint64_t seed, int episode, bool stochastic);

// Mean and standard error of the mean of `values` (sample standard deviation / sqrt(n); 0 for
// one value; {0, 0} for none).
std::pair<double, double> MeanAndStderr(const std::vector<double>& values);

// Fills a mode's means, standard errors (sample standard deviation / sqrt(n); 0 for one
// episode) and score counts from its episodes.
void Summarize(ModeEvaluation* mode, bool has_score);

// Plays options.episodes episodes per requested mode. kInvalidArgument: episodes < 1 or
// no mode requested.
StatusOr<std::vector<ModeEvaluation>> EvaluatePolicy(TrainedPolicy& policy,
                                                     const EvaluationOptions& options);

}  // namespace spirl::train
