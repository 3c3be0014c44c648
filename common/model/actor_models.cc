#include "common/model/actor_models.h"

#include "common/config/train_config.h"
#include "common/model/prior_temperature.h"

namespace spirl::model {

StatusOr<ActorModels> BuildActorModels(const proto::TrainConfig& train, const ObsSpec& spec,
                                       int env_action_dim) {
  ActorModels m;
  const proto::SacMethod method = train.agent().method();
  const proto::SkillModelConfig* prior_config = nullptr;
  int action_dim = env_action_dim;
  if (config::IsSkillMethod(method)) {
    auto skill = model::LoadSkillModel(train.skill_model());
    if (!skill.ok()) return skill.status().WithContext("skill_model " + train.skill_model());
    m.skill = std::move(*skill);
    prior_config = &m.skill.model->config();
    action_dim = static_cast<int>(prior_config->latent_dim());
    m.env_spec.set_horizon(prior_config->horizon());
  } else {
    m.env_spec.set_horizon(1);
  }
  if (config::UsesFlatPrior(method)) {
    auto flat = model::LoadFlatPrior(train.flat_prior());
    if (!flat.ok()) return flat.status().WithContext("flat_prior " + train.flat_prior());
    m.flat_prior = std::move(*flat);
    prior_config = &m.flat_prior.spec.model();
  }
  ApplyPriorTemperature(train.agent(), &m.skill, &m.flat_prior);
  if (!config::HasPriorShapedPolicy(method)) prior_config = nullptr;
  // The initial values do not matter: the actor waits for the learner's first snapshot.
  nn::Rng init(train.run().seed());
  SPIRL_ASSIGN_OR_RETURN(
      m.policy, model::PolicyNet::Create(train.agent(), spec, action_dim, prior_config, &init));
  if (train.agent().policy_spread_from_prior() && m.skill.model != nullptr) {
    m.policy->UseSpreadOf(&m.skill.model->prior(), config::PolicyInitLogStdShift(train.agent()));
  }
  m.env_spec.set_obs_dim(static_cast<uint32_t>(spec.dim));
  m.env_spec.set_action_dim(static_cast<uint32_t>(action_dim));
  return m;
}

}  // namespace spirl::model
