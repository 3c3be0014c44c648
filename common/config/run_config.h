#pragma once
// Validation of RunConfig (run directory, seed, log level): the first typed config and the
// example that later configs' Validate functions follow (see config_errors.h).

#include "common/config/config_errors.h"
#include "common/status.h"
#include "proto/config.pb.h"

namespace spirl::config {

inline constexpr char kDefaultRunDir[] = "runs/default";
inline constexpr char kDefaultLogLevel[] = "info";

// Fills defaults (empty run_dir -> "runs/default", empty log_level -> "info") and records
// errors (log_level not one of trace|debug|info|warn|error) into `errors`. For configs that
// embed a RunConfig: ValidateRunConfig(c->mutable_run(), errors.Nested("run")).
void ValidateRunConfig(proto::RunConfig* config, ConfigErrors errors);

// The same for a stand-alone RunConfig; InvalidArgument listing every problem.
Status ValidateRunConfig(proto::RunConfig* config);

}  // namespace spirl::config
