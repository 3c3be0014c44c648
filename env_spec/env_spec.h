#pragma once
// What an agent sees of a TrainConfig's task, computed from the config alone (no simulator):
// the learner daemon and the replay build their networks and check inserts from it, and the
// environments use the same functions, so the spec and the simulation cannot disagree.
// Threading: plain functions.

#include "common/obs/obs_spec.h"
#include "common/status.h"
#include "env_spec/action_spec.h"
#include "env_spec/reward_bounds.h"
#include "proto/sac.pb.h"

namespace spirl::envs {

// The observation and action layout of one environment, and its rewards' bounds.
struct EnvSpec {
  ObsSpec observation;
  ActionSpec action;
  RewardBounds reward;
};

// The spec of `config`'s task: exactly MakeEnv(config)'s observation_spec() and action_spec().
// Rewards: maze 0 or 1 per step (at most episode_length per episode); kitchen 1 per subtask
// of `tasks` (at most one episode's worth, failure_penalty on a physics failure, which ends
// the episode); block stacking: level_reward x the tower's height in block sizes plus up
// to 2 per block each step, or failure_penalty.
// Errors as MakeEnv's for the domain and the task options (the maze's layout is not resolved:
// it does not change the spec).
StatusOr<EnvSpec> EnvSpecFor(const proto::TrainConfig& config);

}  // namespace spirl::envs
