#pragma once
// KitchenEnvConfig (proto/kitchen.proto) <-> KitchenEnvOptions: documented defaults for
// zero/unset fields, and the fully explicit config of a set of options; and the
// observation and action specs of a set of options, without building an environment.

#include <vector>

#include "common/obs/obs_spec.h"
#include "common/status.h"
#include "env_spec/action_spec.h"
#include "env_spec/kitchen/kitchen_subtasks.h"
#include "proto/kitchen.pb.h"

namespace spirl::envs {

// Episode, action and reward settings; the defaults are the target task.
struct KitchenEnvOptions {
  // Subtasks that earn reward, in the target order.
  std::vector<kitchen::Subtask> tasks = {kitchen::kAllSubtasks.begin(),
                                         kitchen::kAllSubtasks.end()};
  bool ordered_rewards = true;
  // With ordered_rewards: a target subtask done before its turn ends the rewards.
  bool strict_order = true;
  int episode_length = 280;
  int frame_skip = 40;         // 40 x 2 ms: 0.08 s per control step
  double action_scale = 0.04;  // metres of servo target per control step at |a| = 1
  bool observe_completion = true;
  // End the episode once every subtask of `tasks` is rewarded, or (strict_order) once the
  // sequence is broken (the target task); data
  // collection turns this off so that each scripted plan runs to its end.
  bool end_when_done = true;
  double start_noise = 0.03;   // end-effector start x, y uniform within +- this (m)
  double object_noise = 0.01;  // kettle x, y +- this (m); door, knob in [0, this] rad
  double failure_penalty = -1.0;
  kitchen::SubtaskGoals goals;
};

// Checks options without building an environment (the checks of KitchenEnv::Create).
Status ValidateKitchenEnvOptions(const KitchenEnvOptions& options);

// Options from a config; kInvalidArgument naming the field when the result is invalid.
StatusOr<KitchenEnvOptions> KitchenEnvOptionsFromConfig(const proto::KitchenEnvConfig& config);

// Every field set explicitly from `options`.
proto::KitchenEnvConfig KitchenEnvConfigFromOptions(const KitchenEnvOptions& options);

// "ee_position" (3), "ee_velocity" (3), "finger_opening" (1), "finger_velocity" (1),
// "microwave" (2), "kettle" (13), "burner_knob" (2), "light_switch" (2), and "completed"
// (one per subtask) when observe_completion is on.
ObsSpec KitchenObservationSpec(const KitchenEnvOptions& options);

// End-effector servo targets (x, y, z) and the finger command, in [-1, 1].
ActionSpec KitchenActionSpec();

}  // namespace spirl::envs
