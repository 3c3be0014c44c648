#pragma once
// Validation of `spirl pretrain` configs: fills defaults (the reference's maze settings) and
// reports every bad field at once.

#include "common/status.h"
#include "proto/skill_model.pb.h"

namespace spirl::learner {

// `domain` comes from the dataset header (it picks the default prior inputs).
Status ValidatePretrainConfig(proto::PretrainConfig* config, const std::string& domain);

// Reads the dataset's header for its domain, then ValidatePretrainConfig; returns the domain.
// Errors: an empty dataset field, the reader's (NotFound, DataLoss), validation's.
StatusOr<std::string> ResolvePretrainConfig(proto::PretrainConfig* config);

}  // namespace spirl::learner
