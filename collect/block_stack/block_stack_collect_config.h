#pragma once
// BlockStackCollectConfig (proto/block_stack.proto) <-> BlockStackCollectOptions: defaults
// for zero/unset fields, and the config a set of options corresponds to (--print-config).

#include <string>

#include "collect/block_stack/block_stack_collector.h"
#include "common/status.h"
#include "proto/block_stack.pb.h"

namespace spirl::collect {

// Collection options from a config; kInvalidArgument naming the field.
StatusOr<BlockStackCollectOptions> BlockStackCollectOptionsFromConfig(
    const proto::BlockStackCollectConfig& config);

// The output path of a config (default "data/block_stack.spirlds").
std::string BlockStackCollectOutput(const proto::BlockStackCollectConfig& config);

// Every field set explicitly from `options`.
proto::BlockStackCollectConfig BlockStackCollectConfigFromOptions(
    const BlockStackCollectOptions& options, const std::string& out);

}  // namespace spirl::collect
