#pragma once
// KitchenEnvConfig (proto/kitchen.proto) <-> KitchenEnvOptions: documented defaults for
// zero/unset fields, and the fully explicit config of a set of options.

#include "actor/envs/kitchen/kitchen_env.h"
#include "common/status.h"
#include "proto/kitchen.pb.h"

namespace spirl::actor {

// Options from a config; kInvalidArgument naming the field when the result is invalid.
StatusOr<KitchenEnvOptions> KitchenEnvOptionsFromConfig(const proto::KitchenEnvConfig& config);

// Every field set explicitly from `options`.
proto::KitchenEnvConfig KitchenEnvConfigFromOptions(const KitchenEnvOptions& options);

}  // namespace spirl::actor
