#include "envs/episode_runner.h"

#include "common/nn/random.h"
#include "common/status.h"

namespace spirl::envs {

EpisodeSummary SummarizeEpisodes(std::span<const EpisodeResult> episodes) {
  EpisodeSummary summary;
  const int n = static_cast<int>(episodes.size());
  for (const EpisodeResult& e : episodes) {
    summary.success_rate += e.success ? 1.0 / n : 0.0;
    summary.mean_return += e.ret / n;
    summary.mean_score += e.score / n;
  }
  summary.episodes = n;
  return summary;
}

uint64_t EvaluationSeed(uint64_t round, int episode, bool stochastic) {
  return nn::MixSeed(round * 1000 + static_cast<uint64_t>(episode) + (stochastic ? 500 : 0));
}

EpisodeRunner::EpisodeRunner(Env* env, model::SkillExecutor* executor)
    : env_(env), executor_(executor), obs_(env->observation_spec().dim) {}

void EpisodeRunner::Reset(uint64_t seed, const EpisodeObserver& observer) {
  env_->Reset(seed, obs_);
  episode_ = EpisodeResult{.seed = seed};
  done_ = false;
  if (observer) observer(0, obs_);
}

Decision EpisodeRunner::Step(const EpisodePolicy& policy, const EpisodeObserver& observer) {
  SPIRL_CHECK(!done_, "EpisodeRunner::Step after the episode ended (Reset first)");
  Decision decision{.action = policy(obs_)};
  ++episode_.decisions;
  const int h = horizon();
  if (executor_ != nullptr) executor_->Begin(decision.action);
  for (int k = 0; k < h && !decision.done; ++k) {
    const nn::Vector a = executor_ != nullptr ? executor_->Action(k, obs_) : decision.action;
    const StepResult r = env_->Step(std::span<const float>(a.data(), a.size()), obs_);
    decision.reward += r.reward;
    decision.done = r.done;
    decision.truncated = r.done && r.info.truncated;
    ++decision.steps;
    episode_.ret += r.reward;
    episode_.success = episode_.success || r.info.success;
    ++episode_.length;
    if (observer) observer(episode_.length, obs_);
  }
  done_ = decision.done;
  episode_.score = env_->episode_score().value_or(0.0);
  return decision;
}

EpisodeResult EpisodeRunner::Run(uint64_t seed, const EpisodePolicy& policy,
                                 const EpisodeObserver& observer) {
  Reset(seed, observer);
  while (!done_) Step(policy, observer);
  return episode_;
}

}  // namespace spirl::envs
