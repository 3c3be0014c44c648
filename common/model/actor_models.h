#pragma once
// ActorModels: what an actor or evaluator runs, rebuilt from the run's TrainConfig: the
// frozen pretrained skill model (skill methods), a PolicyNet of the learner's shape (its
// parameters come from snapshots) and the EnvSpec every peer of the run must agree on.
// Threading: the models are not thread-safe; one owner thread.

#include <memory>

#include "common/model/flat_prior_io.h"
#include "common/model/policy_net.h"
#include "common/model/skill_model_io.h"
#include "common/obs/obs_spec.h"
#include "common/status.h"
#include "proto/sac.pb.h"
#include "proto/service.pb.h"

namespace spirl::model {

struct ActorModels {
  model::LoadedSkillModel skill;      // skill methods only (skill.model == nullptr otherwise)
  model::LoadedFlatPrior flat_prior;  // FLAT_PRIOR / BC_SAC: its spec shapes the policy
  std::unique_ptr<model::PolicyNet> policy;
  proto::EnvSpec env_spec;  // obs_dim, executed action dim, horizon (1 = flat)
};

// `train` must be validated (config::ValidateTrainConfig). Loads train.skill_model or
// train.flat_prior as the method needs, its prior at agent.prior_temperature
// (ApplyPriorTemperature). Errors: the model files are missing or do not fit
// the environment (`spec`, `env_action_dim`), naming the path.
StatusOr<ActorModels> BuildActorModels(const proto::TrainConfig& train, const ObsSpec& spec,
                                       int env_action_dim);

}  // namespace spirl::model
