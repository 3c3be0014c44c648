#pragma once
// What an agent sees of a TrainConfig's task, computed from the config alone (no simulator):
// the learner daemon and the replay build their networks and check inserts from it, and the
// environments use the same functions, so the spec and the simulation cannot disagree.
// Threading: plain functions.

#include "common/obs/obs_spec.h"
#include "common/status.h"
#include "env_spec/action_spec.h"
#include "proto/sac.pb.h"

namespace spirl::envs {

// The observation and action layout of one environment.
struct EnvSpec {
  ObsSpec observation;
  ActionSpec action;
};

// The spec of `config`'s task: exactly MakeEnv(config)'s observation_spec() and action_spec().
// Errors as MakeEnv's for the domain and the task options (the maze's layout is not resolved:
// it does not change the spec).
StatusOr<EnvSpec> EnvSpecFor(const proto::TrainConfig& config);

}  // namespace spirl::envs
