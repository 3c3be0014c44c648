#include "learner/sac/agent_factory.h"

#include <algorithm>

#include "common/config/train_config.h"
#include "common/model/prior_temperature.h"
#include "env_spec/env_spec.h"

namespace spirl::learner {

namespace {

// A model pretrained on one domain's data cannot drive another domain's task; say so before
// the observation parts fail to match. Models saved without a domain are not checked.
Status CheckModelDomain(const std::string& what, const std::string& dir,
                        const std::string& model_domain, const std::string& task_domain) {
  if (model_domain.empty() || model_domain == task_domain) return OkStatus();
  return InvalidArgumentError(what + ": " + dir + " was pretrained on domain \"" + model_domain +
                              "\" data but the task's domain is \"" + task_domain + "\"");
}

int SkillHorizon(const proto::TrainConfig& config, const PretrainedModels& models) {
  const bool skills =
      config::IsSkillMethod(config.agent().method()) && models.skill.model != nullptr;
  return skills ? static_cast<int>(models.skill.spec.model().horizon()) : 1;
}

}  // namespace

StatusOr<PretrainedModels> LoadPretrainedModels(const proto::TrainConfig& config) {
  SPIRL_ASSIGN_OR_RETURN(std::string domain, config::TrainDomain(config));
  PretrainedModels models;
  if (config::IsSkillMethod(config.agent().method())) {
    SPIRL_ASSIGN_OR_RETURN(models.skill, model::LoadSkillModel(config.skill_model()));
    SPIRL_RETURN_IF_ERROR(
        CheckModelDomain("skill_model", config.skill_model(), models.skill.spec.domain(), domain));
  }
  if (config::UsesFlatPrior(config.agent().method())) {
    SPIRL_ASSIGN_OR_RETURN(models.flat_prior, model::LoadFlatPrior(config.flat_prior()));
    SPIRL_RETURN_IF_ERROR(CheckModelDomain("flat_prior", config.flat_prior(),
                                           models.flat_prior.spec.domain(), domain));
  }
  model::ApplyPriorTemperature(config.agent(), &models.skill, &models.flat_prior);
  return models;
}

StatusOr<std::unique_ptr<SacAgent>> CreateSacAgent(const proto::TrainConfig& config,
                                                   PretrainedModels& models,
                                                   const ObsSpec& obs_spec, int env_action_dim) {
  SPIRL_ASSIGN_OR_RETURN(
      std::unique_ptr<SacAgent> agent,
      SacAgent::Create(config.agent(), obs_spec, env_action_dim, models.skill.model.get(),
                       config.run().seed(), models.flat_prior.net.get(),
                       models.flat_prior.net ? &models.flat_prior.spec.model() : nullptr));
  SPIRL_ASSIGN_OR_RETURN(envs::EnvSpec task, envs::EnvSpecFor(config));
  const int horizon = SkillHorizon(config, models);
  SPIRL_RETURN_IF_ERROR(
      agent->SetThreads(static_cast<int>(std::max<uint32_t>(1, config.run().threads()))));
  envs::RewardBounds rewards = task.reward;
  if (config.bootstrap_at_time_limit()) {
    // Bootstrapped through the time limit, a value holds more than one episode's rewards.
    rewards.return_min = -envs::RewardBounds::kInf;
    rewards.return_max = envs::RewardBounds::kInf;
  }
  agent->SetQBounds(
      ResolveQBounds(config.agent(), QBoundsFromRewards(rewards, config.agent().gamma(), horizon)));
  return agent;
}

proto::EnvSpec MakeEnvSpec(const proto::TrainConfig& config, const PretrainedModels& models,
                           const ObsSpec& obs_spec, int agent_action_dim) {
  proto::EnvSpec spec;
  spec.set_obs_dim(static_cast<uint32_t>(obs_spec.dim));
  spec.set_action_dim(static_cast<uint32_t>(agent_action_dim));
  spec.set_horizon(static_cast<uint32_t>(SkillHorizon(config, models)));
  return spec;
}

}  // namespace spirl::learner
