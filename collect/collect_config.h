#pragma once
// MazeCollectConfig (proto/maze.proto) <-> MazeCollectOptions: defaults for zero/unset
// fields, and the config a set of options corresponds to (printed with --print-config).

#include <string>

#include "collect/maze_collector.h"
#include "common/status.h"
#include "proto/maze.pb.h"

namespace spirl::collect {

// Collection options and output path from a config; kInvalidArgument naming the field.
StatusOr<MazeCollectOptions> CollectOptionsFromConfig(const proto::MazeCollectConfig& config);

// The output path of a config (default "data/maze.spirlds").
std::string CollectOutput(const proto::MazeCollectConfig& config);

// Every field set explicitly from `options` (the resolved config of a run).
proto::MazeCollectConfig CollectConfigFromOptions(const MazeCollectOptions& options,
                                                  const std::string& out);

}  // namespace spirl::collect
