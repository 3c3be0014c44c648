#include "learner/sac/agent_factory.h"

#include <spdlog/spdlog.h>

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

// A sharpened start (policy_init_temperature) puts the policy a known KL from its prior; held
// there (policy_spread_from_prior), that KL is a floor, and a target at or below it makes
// alpha grow for the whole run. Say what the target leaves for the means and weights.
void LogPolicyInitKl(const proto::SacAgentConfig& agent, int latent_dim, double target) {
  if (!agent.has_policy_init_temperature() || !config::HasPretrainedPrior(agent.method())) return;
  const double start = config::PolicyInitKl(agent, latent_dim);
  if (!agent.policy_spread_from_prior()) {
    spdlog::info(
        "policy_init_temperature {}: the policy starts {:.2f} nats of KL from its prior "
        "({} latent dims); target_divergence {:.3g}",
        agent.policy_init_temperature(), start, latent_dim, target);
  } else if (target > start) {
    spdlog::info(
        "policy_spread_from_prior at policy_init_temperature {}: the held spread costs "
        "{:.2f} nats of KL ({} latent dims); target_divergence {:.3g} leaves {:.2f} for "
        "the means and weights",
        agent.policy_init_temperature(), start, latent_dim, target, target - start);
  } else {
    spdlog::warn(
        "policy_spread_from_prior at policy_init_temperature {}: the held spread alone "
        "costs {:.2f} nats of KL ({} latent dims), and target_divergence {:.3g} is not above "
        "it: alpha will rise for the whole run. Set target_divergence above {:.2f} "
        "(+1 leaves about 1 nat for the means and weights)",
        agent.policy_init_temperature(), start, latent_dim, target, start);
  }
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
  LogPolicyInitKl(config.agent(), agent->action_dim(), agent->target_divergence());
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
