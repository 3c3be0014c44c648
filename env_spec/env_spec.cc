#include "env_spec/env_spec.h"

#include <algorithm>
#include <string>

#include "common/config/train_config.h"
#include "env_spec/block_stack/block_stack_env_config.h"
#include "env_spec/kitchen/kitchen_env_config.h"
#include "env_spec/maze_env_config.h"

namespace spirl::envs {

StatusOr<EnvSpec> EnvSpecFor(const proto::TrainConfig& config) {
  SPIRL_ASSIGN_OR_RETURN(std::string domain, config::TrainDomain(config));
  if (domain == config::kBlockStackDomain) {
    StatusOr<BlockStackEnvOptions> options = BlockStackEnvOptionsFromConfig(config.block_stack());
    if (!options.ok()) return options.status().WithContext("block_stack");
    // envs/block_stack/block_stack_env.cc ComputeReward: level_reward x the counted tower's
    // height in block sizes (below 1.0625 x num_blocks: resting blocks are at most 1.0625
    // sizes apart) + 2 per block above another (1 per lifted one).
    const float n = static_cast<float>(options->num_blocks);
    const float low = std::min(0.0f, static_cast<float>(options->failure_penalty));
    const float high = static_cast<float>(options->level_reward) * 1.0625f * n + 2.0f * n;
    const float steps = static_cast<float>(options->episode_length);
    return EnvSpec{BlockStackObservationSpec(*options), BlockStackActionSpec(),
                   RewardBounds{low, high, low * steps, high * steps}};
  }
  if (domain == config::kKitchenDomain) {
    StatusOr<KitchenEnvOptions> options = KitchenEnvOptionsFromConfig(config.kitchen());
    if (!options.ok()) return options.status().WithContext("kitchen");
    // Each subtask of `tasks` is rewarded 1 once; a physics failure pays failure_penalty and
    // ends the episode.
    const float tasks = static_cast<float>(options->tasks.size());
    const float low = std::min(0.0f, static_cast<float>(options->failure_penalty));
    return EnvSpec{KitchenObservationSpec(*options), KitchenActionSpec(),
                   RewardBounds{low, tasks, low, tasks}};
  }
  SPIRL_ASSIGN_OR_RETURN(MazeEnvOptions options, MazeEnvOptionsFromConfig(config.env()));
  // 1 per step within goal_radius of the goal, else 0; the episode does not end there.
  return EnvSpec{MazeObservationSpec(options), MazeActionSpec(),
                 RewardBounds{0.0f, 1.0f, 0.0f, static_cast<float>(options.episode_length)}};
}

}  // namespace spirl::envs
