#include "actor/service/batched_skill_rollout.h"

#include <algorithm>

#include "common/model/skill_decoder.h"
#include "envs/env_factory.h"
#include "envs/seeding.h"

namespace spirl::actor {
namespace {

std::vector<std::string> Names(const google::protobuf::RepeatedPtrField<std::string>& names) {
  return {names.begin(), names.end()};
}

}  // namespace

uint64_t BatchedSkillRollout::EpisodeSeed(uint64_t seed, uint64_t stream, int env,
                                          uint64_t episode) {
  return envs::DeriveSeed(
      envs::DeriveSeed(envs::DeriveSeed(seed, stream), static_cast<uint64_t>(env)), episode);
}

StatusOr<std::unique_ptr<envs::EnvBatch>> BatchedSkillRollout::MakeEnvs(
    const proto::TrainConfig& train, int n) {
  if (n < 1) return InvalidArgumentError("an actor needs at least one environment");
  return envs::MakeEnvBatch(train, n, /*auto_reset=*/false);
}

StatusOr<std::unique_ptr<envs::EnvBatch>> BatchedSkillRollout::MakeEnvs(
    const proto::MazeEnvConfig& config, int n) {
  proto::TrainConfig train;
  *train.mutable_env() = config;
  return MakeEnvs(train, n);
}

StatusOr<std::unique_ptr<BatchedSkillRollout>> BatchedSkillRollout::Create(
    std::unique_ptr<envs::EnvBatch> envs, model::PolicyNet* policy, model::SkillModel* skill,
    RolloutOptions options) {
  SPIRL_CHECK(envs != nullptr && policy != nullptr,
              "BatchedSkillRollout needs environments and a policy");
  auto r = std::unique_ptr<BatchedSkillRollout>(new BatchedSkillRollout());
  r->policy_ = policy;
  r->skill_ = skill;
  r->options_ = options;
  r->act_root_ = nn::Rng(options.seed).Fork("act").Fork(options.stream);
  r->obs_dim_ = envs->observation_spec().dim;
  r->env_action_dim_ = envs->action_spec().dim;
  r->action_dim_ = policy->action_dim();
  const int n = envs->size();
  if (skill != nullptr) {
    const auto& c = skill->config();
    r->horizon_ = static_cast<int>(c.horizon());
    r->closed_loop_ = skill->decoder().closed_loop();
    if (static_cast<int>(c.latent_dim()) != r->action_dim_) {
      return InvalidArgumentError("the policy acts in " + std::to_string(r->action_dim_) +
                                  " dims, the skill model's latent has " +
                                  std::to_string(c.latent_dim()));
    }
    if (skill->decoder().action_dim() != r->env_action_dim_) {
      return InvalidArgumentError(
          "the skill decoder outputs " + std::to_string(skill->decoder().action_dim()) +
          " action dims, the environment takes " + std::to_string(r->env_action_dim_));
    }
    if (r->closed_loop_) {
      SPIRL_ASSIGN_OR_RETURN(r->decoder_select_, ObsSelector::Create(envs->observation_spec(),
                                                                     Names(c.decoder_obs_parts())));
      if (r->decoder_select_.dim() != skill->decoder().state_dim()) {
        return InvalidArgumentError(
            "the environment's decoder input has " + std::to_string(r->decoder_select_.dim()) +
            " dims, the skill decoder expects " + std::to_string(skill->decoder().state_dim()));
      }
      r->decoder_in_.resize(r->decoder_select_.dim(), n);
    } else {
      r->plan_.resize(static_cast<Eigen::Index>(r->horizon_) * r->env_action_dim_, n);
    }
  } else if (r->action_dim_ != r->env_action_dim_) {
    return InvalidArgumentError("a flat policy acts in " + std::to_string(r->action_dim_) +
                                " dims, the environment takes " +
                                std::to_string(r->env_action_dim_));
  }
  r->envs_ = std::move(envs);
  r->start_.resize(r->obs_dim_, n);
  r->z_.resize(r->action_dim_, n);
  r->low_level_.resize(r->env_action_dim_, n);
  r->t_.assign(n, 0);
  r->reward_.assign(n, 0.0);
  r->episode_.assign(n, 0);
  r->needs_.reserve(n);
  for (int i = 0; i < n; ++i) r->envs_->Reset(i, EpisodeSeed(options.seed, options.stream, i, 0));
  return r;
}

void BatchedSkillRollout::ChooseActions() {
  needs_.clear();
  for (int i = 0; i < envs_->size(); ++i) {
    if (t_[i] == 0) needs_.push_back(i);
  }
  if (needs_.empty()) return;
  const int k = static_cast<int>(needs_.size());
  const Eigen::Map<const nn::Matrix> obs(envs_->observations().data(), obs_dim_, envs_->size());
  gather_.resize(obs_dim_, k);
  for (int c = 0; c < k; ++c) gather_.col(c) = obs.col(needs_[c]);
  nn::Rng rng = act_root_.Fork(round_++);
  const nn::Matrix actions = policy_->Act(gather_, &rng, options_.deterministic);
  for (int c = 0; c < k; ++c) {
    start_.col(needs_[c]) = gather_.col(c);
    z_.col(needs_[c]) = actions.col(c);
    reward_[needs_[c]] = 0.0;
  }
  if (skill_ == nullptr || closed_loop_) return;
  nn::Tape tape;
  const std::vector<nn::Var> plan = skill_->decoder().Decode(tape, tape.Constant(actions), {});
  for (int t = 0; t < horizon_; ++t) {
    const nn::Matrix& a = plan[t].value();
    for (int c = 0; c < k; ++c) {
      plan_.block(static_cast<Eigen::Index>(t) * env_action_dim_, needs_[c], env_action_dim_, 1) =
          a.col(c);
    }
  }
}

void BatchedSkillRollout::FillLowLevelActions() {
  const int n = envs_->size();
  if (skill_ == nullptr) {
    low_level_ = z_;
    return;
  }
  if (!closed_loop_) {
    for (int i = 0; i < n; ++i) {
      low_level_.col(i) =
          plan_.block(static_cast<Eigen::Index>(t_[i]) * env_action_dim_, i, env_action_dim_, 1);
    }
    return;
  }
  for (int i = 0; i < n; ++i) {
    decoder_select_.Apply(
        envs_->observation(i),
        std::span<float>(decoder_in_.col(i).data(), static_cast<size_t>(decoder_in_.rows())));
  }
  nn::Tape tape;
  auto& decoder = static_cast<model::ClosedLoopDecoder&>(skill_->decoder());
  low_level_ = decoder.DecodeStep(tape, tape.Constant(z_), tape.Constant(decoder_in_)).value();
}

void BatchedSkillRollout::Step(uint64_t policy_version, TransitionBlock* out) {
  ChooseActions();
  FillLowLevelActions();
  envs_->Step(std::span<const float>(low_level_.data(), static_cast<size_t>(low_level_.size())));
  const int n = envs_->size();
  env_steps_ += n;
  for (int i = 0; i < n; ++i) {
    const envs::StepResult& result = envs_->results()[i];
    reward_[i] += result.reward;
    ++t_[i];
    if (!result.done && t_[i] < horizon_) continue;
    out->Append(std::span<const float>(start_.col(i).data(), static_cast<size_t>(obs_dim_)),
                std::span<const float>(z_.col(i).data(), static_cast<size_t>(action_dim_)),
                static_cast<float>(reward_[i]), envs_->observation(i), result.done,
                static_cast<uint32_t>(t_[i]), policy_version, i);
    ++transitions_;
    t_[i] = 0;
    if (result.done) {
      ++episodes_;
      if (result.info.success) ++successes_;
      envs_->Reset(i, EpisodeSeed(options_.seed, options_.stream, i, ++episode_[i]));
    }
  }
}

}  // namespace spirl::actor
