#pragma once
// KitchenCollectConfig (proto/kitchen.proto) <-> KitchenCollectOptions: defaults for
// zero/unset fields, and the config a set of options corresponds to (--print-config).

#include <string>

#include "collect/kitchen/kitchen_collector.h"
#include "common/status.h"
#include "proto/kitchen.pb.h"

namespace spirl::collect {

// Collection options from a config; kInvalidArgument naming the field.
StatusOr<KitchenCollectOptions> KitchenCollectOptionsFromConfig(
    const proto::KitchenCollectConfig& config);

// The output path of a config (default "data/kitchen.spirlds").
std::string KitchenCollectOutput(const proto::KitchenCollectConfig& config);

// Every field set explicitly from `options`.
proto::KitchenCollectConfig KitchenCollectConfigFromOptions(const KitchenCollectOptions& options,
                                                            const std::string& out);

}  // namespace spirl::collect
