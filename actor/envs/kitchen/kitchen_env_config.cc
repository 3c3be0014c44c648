#include "actor/envs/kitchen/kitchen_env_config.h"

namespace spirl::actor {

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

}  // namespace spirl::actor
