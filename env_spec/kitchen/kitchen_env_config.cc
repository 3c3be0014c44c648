#include "env_spec/kitchen/kitchen_env_config.h"

#include <array>
#include <cmath>
#include <string>

#include "env_spec/kitchen/kitchen_mjcf.h"

namespace spirl::envs {

using kitchen::Subtask;

Status ValidateKitchenEnvOptions(const KitchenEnvOptions& o) {
  if (o.tasks.empty()) return InvalidArgumentError("kitchen tasks must name at least one subtask");
  std::array<bool, kitchen::kNumSubtasks> seen{};
  for (Subtask s : o.tasks) {
    const int i = static_cast<int>(s);
    if (i < 0 || i >= kitchen::kNumSubtasks)
      return InvalidArgumentError("kitchen tasks: bad subtask");
    if (seen[i])
      return InvalidArgumentError(std::string("kitchen tasks lists ") + kitchen::SubtaskName(s) +
                                  " twice");
    seen[i] = true;
  }
  if (o.episode_length <= 0) return InvalidArgumentError("kitchen episode_length must be positive");
  if (o.frame_skip < 1 || o.frame_skip > 1000)
    return InvalidArgumentError("kitchen frame_skip must be in [1, 1000]");
  if (!(o.action_scale > 0.0 && o.action_scale <= 0.2))
    return InvalidArgumentError("kitchen action_scale must be in (0, 0.2] m");
  if (!(o.start_noise >= 0.0 && o.start_noise <= 0.1))
    return InvalidArgumentError("kitchen start_noise must be in [0, 0.1] m");
  if (!(o.object_noise >= 0.0 && o.object_noise <= 0.05))
    return InvalidArgumentError("kitchen object_noise must be in [0, 0.05]");
  if (!std::isfinite(o.failure_penalty))
    return InvalidArgumentError("kitchen failure_penalty must be finite");
  const kitchen::SubtaskGoals& g = o.goals;
  if (!(g.microwave_angle > 0.0 && g.microwave_angle < kitchen::kDoorMaxAngle))
    return InvalidArgumentError("kitchen goals: microwave_angle must be in (0, 1.6) rad");
  if (!(g.kettle_xy > 0.0 && g.kettle_rest_z > 0.0 && g.kettle_speed > 0.0 &&
        g.kettle_upright > 0.0 && g.kettle_upright <= 1.0))
    return InvalidArgumentError("kitchen goals: kettle tolerances must be positive (upright <= 1)");
  if (!(g.knob_angle > 0.0 && g.knob_angle < kitchen::kKnobMaxAngle))
    return InvalidArgumentError("kitchen goals: knob_angle must be in (0, 1.6) rad");
  if (!(g.switch_travel > 0.0 && g.switch_travel < kitchen::kSwitchTravel))
    return InvalidArgumentError("kitchen goals: switch_travel must be in (0, 0.08) m");
  return OkStatus();
}

StatusOr<KitchenEnvOptions> KitchenEnvOptionsFromConfig(const proto::KitchenEnvConfig& c) {
  KitchenEnvOptions o;
  if (!c.tasks().empty()) {
    o.tasks.clear();
    for (const std::string& name : c.tasks()) {
      StatusOr<kitchen::Subtask> subtask = kitchen::SubtaskFromName(name);
      if (!subtask.ok()) return subtask.status().WithContext("tasks");
      o.tasks.push_back(*subtask);
    }
  }
  if (c.has_ordered_rewards()) o.ordered_rewards = c.ordered_rewards();
  if (c.has_strict_order()) o.strict_order = c.strict_order();
  if (c.episode_length() > 0) o.episode_length = static_cast<int>(c.episode_length());
  if (c.frame_skip() > 0) o.frame_skip = static_cast<int>(c.frame_skip());
  if (c.action_scale() != 0.0) o.action_scale = c.action_scale();
  if (c.has_observe_completion()) o.observe_completion = c.observe_completion();
  if (c.has_start_noise()) o.start_noise = c.start_noise();
  if (c.has_object_noise()) o.object_noise = c.object_noise();
  if (c.has_failure_penalty()) o.failure_penalty = c.failure_penalty();
  if (c.has_end_when_done()) o.end_when_done = c.end_when_done();
  const proto::KitchenGoalsConfig& g = c.goals();
  kitchen::SubtaskGoals& goals = o.goals;
  if (g.microwave_angle() != 0.0) goals.microwave_angle = g.microwave_angle();
  if (g.kettle_xy() != 0.0) goals.kettle_xy = g.kettle_xy();
  if (g.kettle_rest_z() != 0.0) goals.kettle_rest_z = g.kettle_rest_z();
  if (g.kettle_speed() != 0.0) goals.kettle_speed = g.kettle_speed();
  if (g.kettle_upright() != 0.0) goals.kettle_upright = g.kettle_upright();
  if (g.knob_angle() != 0.0) goals.knob_angle = g.knob_angle();
  if (g.switch_travel() != 0.0) goals.switch_travel = g.switch_travel();
  SPIRL_RETURN_IF_ERROR(ValidateKitchenEnvOptions(o));
  return o;
}

proto::KitchenEnvConfig KitchenEnvConfigFromOptions(const KitchenEnvOptions& o) {
  proto::KitchenEnvConfig c;
  for (kitchen::Subtask s : o.tasks) c.add_tasks(kitchen::SubtaskName(s));
  c.set_ordered_rewards(o.ordered_rewards);
  c.set_strict_order(o.strict_order);
  c.set_episode_length(static_cast<uint32_t>(o.episode_length));
  c.set_frame_skip(static_cast<uint32_t>(o.frame_skip));
  c.set_action_scale(o.action_scale);
  c.set_observe_completion(o.observe_completion);
  c.set_start_noise(o.start_noise);
  c.set_object_noise(o.object_noise);
  c.set_failure_penalty(o.failure_penalty);
  c.set_end_when_done(o.end_when_done);
  proto::KitchenGoalsConfig* g = c.mutable_goals();
  g->set_microwave_angle(o.goals.microwave_angle);
  g->set_kettle_xy(o.goals.kettle_xy);
  g->set_kettle_rest_z(o.goals.kettle_rest_z);
  g->set_kettle_speed(o.goals.kettle_speed);
  g->set_kettle_upright(o.goals.kettle_upright);
  g->set_knob_angle(o.goals.knob_angle);
  g->set_switch_travel(o.goals.switch_travel);
  return c;
}

ObsSpec KitchenObservationSpec(const KitchenEnvOptions& options) {
  ObsSpec spec;
  spec.Add("ee_position", 3);
  spec.Add("ee_velocity", 3);
  spec.Add("finger_opening", 1);
  spec.Add("finger_velocity", 1);
  spec.Add("microwave", 2);
  spec.Add("kettle", 13);
  spec.Add("burner_knob", 2);
  spec.Add("light_switch", 2);
  if (options.observe_completion) spec.Add("completed", kitchen::kNumSubtasks);
  return spec;
}

ActionSpec KitchenActionSpec() { return {4, -1.0f, 1.0f}; }

}  // namespace spirl::envs
