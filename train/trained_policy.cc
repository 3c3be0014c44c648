#include "train/trained_policy.h"

#include "common/config/text_config.h"
#include "common/config/train_config.h"
#include "common/io/tensor_io.h"
#include "common/nn/parameter_io.h"
#include "envs/env_factory.h"
#include "train/policy_export.h"

namespace spirl::train {

proto::TensorSet PolicyTensorsOf(const proto::TensorSet& agent, model::PolicyNet& policy) {
  const std::vector<io::NamedTensor> expected = nn::ValuesAsNamedTensors(policy.State());
  proto::TensorSet only_policy;
  only_policy.set_format_version(agent.format_version());
  for (const proto::Tensor& t : agent.tensors()) {
    for (const io::NamedTensor& e : expected) {
      if (e.name == t.name()) *only_policy.add_tensors() = t;
    }
  }
  return only_policy;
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

StatusOr<std::unique_ptr<TrainedPolicy>> TrainedPolicy::Load(const std::string& run_dir,
                                                             const std::string& agent_path) {
  std::unique_ptr<TrainedPolicy> p(new TrainedPolicy());
  SPIRL_ASSIGN_OR_RETURN(p->config_,
                         config::LoadTextConfig<proto::TrainConfig>(run_dir + "/config.pbtxt"));
  p->config_ = ResolveRunRelativeModelPaths(run_dir, std::move(p->config_));
  SPIRL_RETURN_IF_ERROR(
      config::ValidateTrainConfig(&p->config_).WithContext(run_dir + "/config.pbtxt"));
  SPIRL_ASSIGN_OR_RETURN(p->env_, envs::MakeEnv(p->config_));
  const ObsSpec& spec = p->env_->observation_spec();
  SPIRL_ASSIGN_OR_RETURN(p->models_,
                         model::BuildActorModels(p->config_, spec, p->env_->action_spec().dim));
  SPIRL_RETURN_IF_ERROR(LoadPolicyTensors(
      agent_path.empty() ? run_dir + "/agent.spirlts" : agent_path, p->models_.policy.get()));
  if (p->models_.skill.model != nullptr) {
    SPIRL_ASSIGN_OR_RETURN(model::SkillExecutor executor,
                           model::SkillExecutor::Create(p->models_.skill.model.get(), spec));
    p->executor_.emplace(std::move(executor));
  }
  p->runner_.emplace(p->env_.get(), p->executor_ ? &*p->executor_ : nullptr);
  return p;
}

envs::EpisodeResult TrainedPolicy::Play(uint64_t seed, bool stochastic,
                                        const envs::EpisodeObserver& observer) {
  nn::Rng rng(seed);
  return runner_->Run(
      seed, [&](std::span<const float> obs) { return models_.policy->Act(obs, &rng, !stochastic); },
      observer);
}

}  // namespace spirl::train
