#pragma once
// Resolution and validation of SkillModelConfig: fills the reference defaults (H = 10,
// nz = 10, width 128, open-loop decoder, Gaussian prior with 1 + 6 layers) and checks ranges.

#include <string>
#include <vector>

#include "common/config/config_errors.h"
#include "proto/skill_model.pb.h"

namespace spirl::model {

// Default prior inputs for a domain: maze -> {"walls", "velocity"}; block_stack -> its
// block-count-independent parts (DefaultDecoderObsParts); others -> {} (all parts).
std::vector<std::string> DefaultPriorObsParts(const std::string& domain);

// Default inputs of a closed-loop decoder (and its encoder): block_stack -> the gripper's
// state and the "nearby_blocks" local view, not "blocks" (5 blocks in the data, 11 in the
// task); others -> {} (all parts).
std::vector<std::string> DefaultDecoderObsParts(const std::string& domain);

// Fills defaults in place and records errors (prefix with errors.Nested("model")).
void ResolveSkillModelConfig(proto::SkillModelConfig* config, const std::string& domain,
                             config::ConfigErrors errors);

}  // namespace spirl::model
