#include "env_spec/env_spec.h"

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
    return EnvSpec{BlockStackObservationSpec(*options), BlockStackActionSpec()};
  }
  if (domain == config::kKitchenDomain) {
    StatusOr<KitchenEnvOptions> options = KitchenEnvOptionsFromConfig(config.kitchen());
    if (!options.ok()) return options.status().WithContext("kitchen");
    return EnvSpec{KitchenObservationSpec(*options), KitchenActionSpec()};
  }
  SPIRL_ASSIGN_OR_RETURN(MazeEnvOptions options, MazeEnvOptionsFromConfig(config.env()));
  return EnvSpec{MazeObservationSpec(options), MazeActionSpec()};
}

}  // namespace spirl::envs
