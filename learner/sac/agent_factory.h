#pragma once
// The SAC agent of a TrainConfig, built the one way both `spirl train` (SacTrainer) and the
// learner daemon build it: the pretrained skill model (skill methods) and flat prior
// (FLAT_PRIOR, BC_SAC) loaded from their run directories, then SacAgent::Create with
// run.seed. Same config -> same initial networks in both.
// Threading: plain functions and data; the returned objects are not thread-safe.

#include <memory>

#include "common/model/flat_prior_io.h"
#include "common/model/skill_model_io.h"
#include "common/obs/obs_spec.h"
#include "common/status.h"
#include "learner/sac/sac_agent.h"
#include "proto/sac.pb.h"
#include "proto/service.pb.h"

namespace spirl::learner {

// The pretrained models an agent refers to (the agent keeps raw pointers into them, so they
// must outlive it).
struct PretrainedModels {
  model::LoadedSkillModel skill;      // set for skill methods
  model::LoadedFlatPrior flat_prior;  // set for FLAT_PRIOR and BC_SAC
};

// Loads what `config.agent().method()` needs, its prior at agent.prior_temperature
// (model::ApplyPriorTemperature). `config` must be validated (config::ValidateTrainConfig). Errors:
// those of LoadSkillModel / LoadFlatPrior (NotFound for a missing directory, ...); InvalidArgument
// when a model was pretrained on another domain's data than the task's (config::TrainDomain).
StatusOr<PretrainedModels> LoadPretrainedModels(const proto::TrainConfig& config);

// SacAgent::Create for `config` on an environment with `obs_spec` and `env_action_dim`, with
// the Q bounds of the task's rewards (agent.q_min / q_max where set).
StatusOr<std::unique_ptr<SacAgent>> CreateSacAgent(const proto::TrainConfig& config,
                                                   PretrainedModels& models,
                                                   const ObsSpec& obs_spec, int env_action_dim);

// What the data of a run means on the wire (Hello.env): the full observation size, the
// agent's action size, and H (the skill horizon; 1 for flat methods).
proto::EnvSpec MakeEnvSpec(const proto::TrainConfig& config, const PretrainedModels& models,
                           const ObsSpec& obs_spec, int agent_action_dim);

}  // namespace spirl::learner
