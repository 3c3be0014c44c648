#pragma once
// Defaults and validation of the downstream-RL configs (proto/sac.proto).

#include "common/config/config_errors.h"
#include "common/status.h"
#include "proto/sac.pb.h"

namespace spirl::learner {

// Fills the reference defaults for the chosen method and records bad fields.
void ResolveSacAgentConfig(proto::SacAgentConfig* config, config::ConfigErrors errors);

// The whole `spirl train` config.
Status ValidateTrainConfig(proto::TrainConfig* config);

bool IsSkillMethod(proto::SacMethod method);

}  // namespace spirl::learner
