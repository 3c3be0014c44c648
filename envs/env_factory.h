#pragma once
// The downstream task of a TrainConfig, whatever its domain: the one place where `spirl
// train`, the actor daemon and the evaluator create environments, plus the name of each
// domain's episode score (the metric besides success, Env::episode_score: stacked blocks for
// block stacking, subtasks completed for the kitchen).
//   TrainConfig -> config::TrainDomain -> maze (`env`) | block_stack (`block_stack`)
//                                         | kitchen (`kitchen`) -> Env(s)
// Threading: plain functions; the environments they return are not thread-safe (env.h).

#include <memory>
#include <string>

#include "common/status.h"
#include "envs/env.h"
#include "envs/env_batch.h"
#include "envs/maze_env.h"
#include "proto/maze.pb.h"
#include "proto/sac.pb.h"

namespace spirl::envs {

// One environment of `config`'s task. kInvalidArgument for an unknown domain, a config that
// sets the other domain's task (config::TrainDomain), or a bad task field (naming it, with
// the "env." / "block_stack." / "kitchen." prefix); the maze's layout errors as MakeMazeEnv's.
StatusOr<std::unique_ptr<Env>> MakeEnv(const proto::TrainConfig& config);

// `num_envs` environments of `config`'s task sharing one compiled model (and layout), in an
// EnvBatch. Errors as MakeEnv, and kInvalidArgument when num_envs < 1.
StatusOr<std::unique_ptr<EnvBatch>> MakeEnvBatch(const proto::TrainConfig& config, int num_envs,
                                                 bool auto_reset = true);

// The metrics column of the domain's episode score, or "" when the domain has none (maze:
// success is its metric). "stacked_blocks" for block stacking, "subtasks_completed" for the
// kitchen. Errors as TrainDomain.
StatusOr<std::string> EpisodeScoreName(const proto::TrainConfig& config);

// Resolves the config's layout (default "target40") and creates the environment.
StatusOr<std::unique_ptr<MazeEnv>> MakeMazeEnv(const proto::MazeEnvConfig& config);

// `num_envs` environments on the config's layout, sharing the layout and one compiled
// model, in an EnvBatch (auto-reset on). kInvalidArgument when num_envs < 1.
StatusOr<std::unique_ptr<EnvBatch>> MakeMazeEnvBatch(const proto::MazeEnvConfig& config,
                                                     int num_envs);

}  // namespace spirl::envs
