#pragma once
// BlockStackEnvConfig (proto/block_stack.proto) <-> BlockStackEnvOptions: documented
// defaults for zero/unset fields, and the fully explicit config of a set of options.

#include "actor/envs/block_stack/block_stack_env.h"
#include "common/status.h"
#include "proto/block_stack.pb.h"

namespace spirl::actor {

// Options from a config; kInvalidArgument naming the field when the result is invalid.
StatusOr<BlockStackEnvOptions> BlockStackEnvOptionsFromConfig(
    const proto::BlockStackEnvConfig& config);

// Every field set explicitly from `options`.
proto::BlockStackEnvConfig BlockStackEnvConfigFromOptions(const BlockStackEnvOptions& options);

// Checks options without building an environment (the checks of BlockStackEnv::Create).
Status ValidateBlockStackEnvOptions(const BlockStackEnvOptions& options);

}  // namespace spirl::actor
