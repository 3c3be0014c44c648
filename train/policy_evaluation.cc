#include "train/policy_evaluation.h"

#include <cmath>

#include "common/nn/random.h"

namespace spirl::train {
std::pair<double, double> MeanAndStderr(const std::vector<double>& values) {
  const double n = static_cast<double>(values.size());
  if (values.empty()) return {0.0, 0.0};
  double sum = 0.0;
  for (double v : values) sum += v;
  const double mean = sum / n;
  if (values.size() < 2) return {mean, 0.0};
  double squares = 0.0;
  for (double v : values) squares += (v - mean) * (v - mean);
  return {mean, std::sqrt(squares / (n - 1.0) / n)};
}

uint64_t EvaluationEpisodeSeed(uint64_t seed, int episode, bool stochastic) {
  // A stream of its own ("eval" in ASCII), so no training or `spirl train` evaluation
  // episode (MixSeed of small counters) shares these seeds.
  return nn::MixSeed(nn::MixSeed(0x6576616cULL ^ (seed * 0x9E3779B97F4A7C15ULL)) +
                     2 * static_cast<uint64_t>(episode) + (stochastic ? 1 : 0));
}

void Summarize(ModeEvaluation* mode, bool has_score) {
  std::vector<double> successes, returns, scores;
  mode->score_counts.clear();
  for (const envs::EpisodeResult& e : mode->episodes) {
    successes.push_back(e.success ? 1.0 : 0.0);
    returns.push_back(e.ret);
    scores.push_back(e.score);
    if (has_score) ++mode->score_counts[std::lround(e.score)];
  }
  std::tie(mode->success_rate, mode->success_stderr) = MeanAndStderr(successes);
  std::tie(mode->mean_return, mode->return_stderr) = MeanAndStderr(returns);
  std::tie(mode->mean_score, mode->score_stderr) = MeanAndStderr(scores);
}

StatusOr<std::vector<ModeEvaluation>> EvaluatePolicy(TrainedPolicy& policy,
                                                     const EvaluationOptions& options) {
  if (options.episodes < 1) {
    return InvalidArgumentError("evaluation episodes must be >= 1, got " +
                                std::to_string(options.episodes));
  }
  if (!options.deterministic && !options.stochastic) {
    return InvalidArgumentError(
        "evaluation needs the deterministic or the stochastic mode (or both)");
  }
  const bool has_score = policy.env().episode_score().has_value();
  std::vector<ModeEvaluation> modes;
  for (bool stochastic : {false, true}) {
    if (stochastic ? !options.stochastic : !options.deterministic) continue;
    ModeEvaluation mode;
    mode.stochastic = stochastic;
    for (int e = 0; e < options.episodes; ++e) {
      const uint64_t seed = options.episode_seed
                                ? options.episode_seed(e, stochastic)
                                : EvaluationEpisodeSeed(options.seed, e, stochastic);
      mode.episodes.push_back(policy.Play(seed, stochastic));
    }
    Summarize(&mode, has_score);
    modes.push_back(std::move(mode));
  }
  return modes;
}

}  // namespace spirl::train
