#include "collect/kitchen/kitchen_collect_config.h"

namespace spirl::collect {

StatusOr<KitchenCollectOptions> KitchenCollectOptionsFromConfig(
    const proto::KitchenCollectConfig& c) {
  KitchenCollectOptions o;
  if (c.episodes() > 0) o.num_episodes = static_cast<int64_t>(c.episodes());
  o.seed = c.seed();
  if (c.workers() > 0) o.num_workers = static_cast<int>(c.workers());
  if (c.max_steps() > 0) o.max_steps = static_cast<int>(c.max_steps());
  if (c.min_subtasks() > 0) o.min_subtasks = static_cast<int>(c.min_subtasks());
  if (c.max_subtasks() > 0) o.max_subtasks = static_cast<int>(c.max_subtasks());
  if (c.has_max_target_run()) o.max_target_run = static_cast<int>(c.max_target_run());
  if (c.has_action_noise()) o.policy.action_noise = c.action_noise();
  if (c.frame_skip() > 0) o.env.frame_skip = static_cast<int>(c.frame_skip());
  if (c.action_scale() != 0.0) o.env.action_scale = c.action_scale();
  if (c.has_start_noise()) o.env.start_noise = c.start_noise();
  if (c.has_object_noise()) o.env.object_noise = c.object_noise();
  SPIRL_RETURN_IF_ERROR(ValidateKitchenCollectOptions(o));
  return o;
}

std::string KitchenCollectOutput(const proto::KitchenCollectConfig& config) {
  return config.out().empty() ? "data/kitchen.spirlds" : config.out();
}

proto::KitchenCollectConfig KitchenCollectConfigFromOptions(const KitchenCollectOptions& o,
                                                            const std::string& out) {
  proto::KitchenCollectConfig c;
  c.set_out(out);
  c.set_episodes(static_cast<uint64_t>(o.num_episodes));
  c.set_seed(o.seed);
  c.set_workers(static_cast<uint32_t>(o.num_workers));
  c.set_max_steps(static_cast<uint32_t>(o.max_steps));
  c.set_min_subtasks(static_cast<uint32_t>(o.min_subtasks));
  c.set_max_subtasks(static_cast<uint32_t>(o.max_subtasks));
  c.set_max_target_run(static_cast<uint32_t>(o.max_target_run));
  c.set_action_noise(o.policy.action_noise);
  c.set_frame_skip(static_cast<uint32_t>(o.env.frame_skip));
  c.set_action_scale(o.env.action_scale);
  c.set_start_noise(o.env.start_noise);
  c.set_object_noise(o.env.object_noise);
  return c;
}

}  // namespace spirl::collect
