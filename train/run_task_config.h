#pragma once
// Where a finished run keeps its task: a `spirl train` run directory's config.pbtxt (a
// TrainConfig) or a `spirl run` directory's service_config.pbtxt (a ServiceConfig, whose train
// section is the task). What `spirl evaluate` and `spirl export` read.

#include <string>

#include "common/status.h"
#include "proto/sac.pb.h"

namespace spirl::train {

// <run_dir>/config.pbtxt, or <run_dir>/service_config.pbtxt when only that one exists.
std::string RunConfigPath(const std::string& run_dir);

// The TrainConfig in a file: a TrainConfig, or the train section of a ServiceConfig. On a file
// that is neither, kInvalidArgument with both parsers' errors (each names its line).
StatusOr<proto::TrainConfig> LoadTrainConfigOf(const std::string& path);

// LoadTrainConfigOf(config_path), its relative model paths resolved against `run_dir` where
// they exist there (ResolveRunRelativeModelPaths; "" = as written), validated
// (config::ValidateTrainConfig, errors prefixed with config_path): a finished run's task, as
// `spirl evaluate` and `spirl value-trace` rebuild it.
StatusOr<proto::TrainConfig> LoadValidatedTrainConfig(const std::string& config_path,
                                                      const std::string& run_dir);

}  // namespace spirl::train
