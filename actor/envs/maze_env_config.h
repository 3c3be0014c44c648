#pragma once
// MazeEnvConfig (proto/maze.proto) -> MazeEnvOptions and a ready environment: the one place
// that applies the config's defaults and checks its values.

#include <memory>

#include "actor/envs/env_batch.h"
#include "actor/envs/maze_env.h"
#include "common/status.h"
#include "proto/maze.pb.h"

namespace spirl::actor {

// Options with defaults filled in for zero/unset fields; kInvalidArgument naming the field.
StatusOr<MazeEnvOptions> MazeEnvOptionsFromConfig(const proto::MazeEnvConfig& config);

// Resolves the config's layout (default "target40") and creates the environment.
StatusOr<std::unique_ptr<MazeEnv>> MakeMazeEnv(const proto::MazeEnvConfig& config);

// `num_envs` environments on the config's layout, sharing the layout and one compiled
// model, in an EnvBatch (auto-reset on). kInvalidArgument when num_envs < 1.
StatusOr<std::unique_ptr<EnvBatch>> MakeMazeEnvBatch(const proto::MazeEnvConfig& config,
                                                     int num_envs);

}  // namespace spirl::actor
