#include "envs/env_batch.h"

#include <algorithm>

#include "envs/seeding.h"

namespace spirl::envs {

EnvBatch::EnvBatch(std::vector<std::unique_ptr<Env>> envs, bool auto_reset)
    : envs_(std::move(envs)), auto_reset_(auto_reset) {
  SPIRL_CHECK(!envs_.empty(), "EnvBatch needs at least one environment");
  obs_dim_ = envs_.front()->observation_spec().dim;
  action_dim_ = envs_.front()->action_spec().dim;
  for (const auto& env : envs_) {
    SPIRL_CHECK(env->observation_spec().dim == obs_dim_ && env->action_spec().dim == action_dim_,
                "EnvBatch environments must share observation and action specs");
  }
  observations_.assign(envs_.size() * obs_dim_, 0.0f);
  final_observations_.assign(envs_.size() * obs_dim_, 0.0f);
  rewards_.assign(envs_.size(), 0.0f);
  results_.assign(envs_.size(), StepResult{});
  env_seed_.assign(envs_.size(), 0);
  episode_index_.assign(envs_.size(), 0);
}

std::span<float> EnvBatch::Row(std::vector<float>& buffer, int i) {
  return std::span<float>(buffer).subspan(static_cast<size_t>(i) * obs_dim_, obs_dim_);
}

std::span<const float> EnvBatch::observation(int i) const {
  return std::span<const float>(observations_).subspan(static_cast<size_t>(i) * obs_dim_, obs_dim_);
}

std::span<const float> EnvBatch::final_observation(int i) const {
  return std::span<const float>(final_observations_)
      .subspan(static_cast<size_t>(i) * obs_dim_, obs_dim_);
}

void EnvBatch::ResetOne(int i) {
  envs_[i]->Reset(DeriveSeed(env_seed_[i], episode_index_[i]++), Row(observations_, i));
}

void EnvBatch::Reset(int i, uint64_t seed) {
  envs_[i]->Reset(seed, Row(observations_, i));
  results_[i] = StepResult{};
}

void EnvBatch::ResetAll(uint64_t seed) {
  for (int i = 0; i < size(); ++i) {
    env_seed_[i] = DeriveSeed(seed, static_cast<uint64_t>(i));
    episode_index_[i] = 0;
    ResetOne(i);
    results_[i] = StepResult{};
  }
}

void EnvBatch::Step(std::span<const float> actions) {
  SPIRL_CHECK(actions.size() >= envs_.size() * action_dim_,
              "EnvBatch::Step needs N x action_dim actions");
  for (int i = 0; i < size(); ++i) {
    SPIRL_CHECK(!results_[i].done || auto_reset_,
                "EnvBatch::Step on a done environment; Reset it first");
    results_[i] = envs_[i]->Step(actions.subspan(static_cast<size_t>(i) * action_dim_, action_dim_),
                                 Row(observations_, i));
    rewards_[i] = results_[i].reward;
    if (!results_[i].done) continue;
    ++finished_;
    successes_ += results_[i].info.success ? 1 : 0;
    if (auto_reset_) {
      std::copy_n(observations_.begin() + static_cast<size_t>(i) * obs_dim_, obs_dim_,
                  final_observations_.begin() + static_cast<size_t>(i) * obs_dim_);
      ResetOne(i);
    }
  }
}

}  // namespace spirl::envs
