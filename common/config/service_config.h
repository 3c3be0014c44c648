#pragma once
// Defaults, validation and the fingerprint of the distributed service's config
// (proto/service.proto). Every daemon loads the same file with LoadServiceConfig.

#include <string>

#include "common/status.h"
#include "proto/service.pb.h"

namespace spirl::config {

inline constexpr char kDefaultReplayEndpoint[] = "tcp://127.0.0.1:7460";
inline constexpr char kDefaultParamsEndpoint[] = "tcp://127.0.0.1:7461";
inline constexpr char kDefaultSnapshotEndpoint[] = "tcp://127.0.0.1:7462";

// Fills every documented default (the train section as ValidateTrainConfig does) and
// returns InvalidArgument listing every bad field.
Status ValidateServiceConfig(proto::ServiceConfig* config);

// Loads and validates a ServiceConfig file (errors are prefixed with the path).
StatusOr<proto::ServiceConfig> LoadServiceConfig(const std::string& path);

// 16 hex digits identifying what the data means and how it is learned: the environment,
// the agent, the replay ratio and n-step targets. Paths, run length, evaluation and socket settings
// do not enter, so daemons on different machines with different paths agree.
std::string ConfigFingerprint(const proto::ServiceConfig& config);

}  // namespace spirl::config
