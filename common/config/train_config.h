#pragma once
// Defaults and validation of the downstream-RL configs (proto/sac.proto).

#include "common/config/config_errors.h"
#include "common/status.h"
#include "proto/sac.pb.h"

namespace spirl::config {

// Fills the reference defaults for the chosen method and records bad fields.
void ResolveSacAgentConfig(proto::SacAgentConfig* config, ConfigErrors errors);

// The whole `spirl train` config.
Status ValidateTrainConfig(proto::TrainConfig* config);

bool IsSkillMethod(proto::SacMethod method);      // acts in skill space (needs a skill model)
bool UsesFlatPrior(proto::SacMethod method);      // needs a flat-mode pretrained p(a|s)
bool HasPriorShapedPolicy(proto::SacMethod method);  // policy = prior architecture (BatchNorm MLP)

}  // namespace spirl::config
