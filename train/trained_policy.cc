#include "train/trained_policy.h"

#include <filesystem>

#include "common/config/text_config.h"
#include "common/config/train_config.h"
#include "common/io/tensor_io.h"
#include "common/nn/parameter_io.h"
#include "envs/env_factory.h"
#include "train/policy_export.h"
#include "train/run_task_config.h"

namespace spirl::train {

proto::TensorSet PolicyTensorsOf(const proto::TensorSet& agent, model::PolicyNet& policy) {
  return io::TensorsNamedIn(agent, nn::ValuesAsNamedTensors(policy.State()));
}

namespace {

// The policy's tensors out of an agent file, by the policy's own names.
Status LoadPolicyTensors(const std::string& path, model::PolicyNet* policy) {
  SPIRL_ASSIGN_OR_RETURN(proto::TensorSet agent, io::LoadTensorSet(path));
  return io::UnpackTensors(PolicyTensorsOf(agent, *policy),
                           nn::ValuesAsNamedTensors(policy->State()))
      .WithContext(path);
}

}  // namespace

StatusOr<std::unique_ptr<TrainedPolicy>> TrainedPolicy::LoadTask(const std::string& config_path,
                                                                 const std::string& run_dir) {
  std::unique_ptr<TrainedPolicy> p(new TrainedPolicy());
  SPIRL_ASSIGN_OR_RETURN(p->config_, LoadValidatedTrainConfig(config_path, run_dir));
  SPIRL_ASSIGN_OR_RETURN(p->env_, envs::MakeEnv(p->config_));
  const ObsSpec& spec = p->env_->observation_spec();
  SPIRL_ASSIGN_OR_RETURN(p->models_,
                         model::BuildActorModels(p->config_, spec, p->env_->action_spec().dim));
  if (p->models_.skill.model != nullptr) {
    SPIRL_ASSIGN_OR_RETURN(model::SkillExecutor executor,
                           model::SkillExecutor::Create(p->models_.skill.model.get(), spec));
    p->executor_.emplace(std::move(executor));
  }
  p->runner_.emplace(p->env_.get(), p->executor_ ? &*p->executor_ : nullptr);
  return p;
}

StatusOr<std::unique_ptr<TrainedPolicy>> TrainedPolicy::Load(const std::string& run_dir,
                                                             const std::string& agent_path) {
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<TrainedPolicy> p,
                         LoadTask(RunConfigPath(run_dir), run_dir));
  SPIRL_RETURN_IF_ERROR(LoadPolicyTensors(
      agent_path.empty() ? run_dir + "/agent.spirlts" : agent_path, p->models_.policy.get()));
  return p;
}

StatusOr<std::unique_ptr<TrainedPolicy>> TrainedPolicy::LoadPrior(const std::string& run) {
  std::error_code ec;
  const bool is_dir = std::filesystem::is_directory(run, ec);
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<TrainedPolicy> p,
                         LoadTask(is_dir ? RunConfigPath(run) : run, is_dir ? run : ""));
  const proto::SacMethod method = p->config_.agent().method();
  if (method == proto::FLAT_SAC) {
    return InvalidArgumentError(
        "the prior alone: method FLAT_SAC has no prior (the other methods have one: the skill "
        "prior, N(0, I) for SSP_NO_PRIOR and SSP_ENTROPY, the flat prior for FLAT_PRIOR and "
        "BC_SAC)");
  }
  p->act_with_prior_ = true;
  if (p->models_.skill.model != nullptr && !config::IsSkillMethodWithoutPrior(method)) {
    p->prior_ = &p->models_.skill.model->prior();
  } else if (p->models_.flat_prior.net != nullptr) {
    p->prior_ = p->models_.flat_prior.net.get();
  }
  return p;
}

envs::EpisodeResult TrainedPolicy::Play(uint64_t seed, bool stochastic,
                                        const envs::EpisodeObserver& observer) {
  nn::Rng rng(seed);
  return runner_->Run(
      seed,
      [&](std::span<const float> obs) {
        return act_with_prior_
                   ? models_.policy->ActWithPrior(prior_, obs, &rng, !stochastic, temperature_)
                   : models_.policy->Act(obs, &rng, !stochastic, temperature_);
      },
      observer);
}

}  // namespace spirl::train
