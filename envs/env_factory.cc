#include "envs/env_factory.h"

#include <vector>

#include "common/config/train_config.h"
#include "env_spec/block_stack/block_stack_env_config.h"
#include "env_spec/kitchen/kitchen_env_config.h"
#include "envs/block_stack/block_stack_env.h"
#include "envs/builtin_layouts.h"
#include "envs/kitchen/kitchen_env.h"
#include "envs/maze_env.h"

namespace spirl::envs {
namespace {

StatusOr<std::vector<std::unique_ptr<Env>>> MakeMazeEnvs(const proto::MazeEnvConfig& config,
                                                         int n) {
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<MazeEnv> first, MakeMazeEnv(config));
  // The rest share the first one's layout and compiled model.
  std::shared_ptr<const MazeLayout> layout = first->shared_layout();
  SharedMjModel model = first->shared_model();
  const MazeEnvOptions options = first->options();
  std::vector<std::unique_ptr<Env>> envs;
  envs.push_back(std::move(first));
  for (int i = 1; i < n; ++i) {
    SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<MazeEnv> env, MazeEnv::Create(layout, options, model));
    envs.push_back(std::move(env));
  }
  return envs;
}

StatusOr<std::vector<std::unique_ptr<Env>>> MakeBlockStackEnvs(
    const proto::BlockStackEnvConfig& config, int n) {
  StatusOr<BlockStackEnvOptions> options = BlockStackEnvOptionsFromConfig(config);
  if (!options.ok()) return options.status().WithContext("block_stack");
  SharedMjModel model = BlockStackEnv::ModelFor(options->num_blocks);
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < n; ++i) {
    StatusOr<std::unique_ptr<BlockStackEnv>> env = BlockStackEnv::Create(*options, model);
    if (!env.ok()) return env.status().WithContext("block_stack");
    envs.push_back(std::move(env).value());
  }
  return envs;
}

StatusOr<std::vector<std::unique_ptr<Env>>> MakeKitchenEnvs(const proto::KitchenEnvConfig& config,
                                                            int n) {
  StatusOr<KitchenEnvOptions> options = KitchenEnvOptionsFromConfig(config);
  if (!options.ok()) return options.status().WithContext("kitchen");
  SharedMjModel model = KitchenEnv::SharedModel();
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < n; ++i) {
    StatusOr<std::unique_ptr<KitchenEnv>> env = KitchenEnv::Create(*options, model);
    if (!env.ok()) return env.status().WithContext("kitchen");
    envs.push_back(std::move(env).value());
  }
  return envs;
}

StatusOr<std::vector<std::unique_ptr<Env>>> MakeEnvs(const proto::TrainConfig& config, int n) {
  if (n < 1)
    return InvalidArgumentError("an environment batch needs at least one environment, got " +
                                std::to_string(n));
  SPIRL_ASSIGN_OR_RETURN(std::string domain, config::TrainDomain(config));
  if (domain == config::kBlockStackDomain) return MakeBlockStackEnvs(config.block_stack(), n);
  if (domain == config::kKitchenDomain) return MakeKitchenEnvs(config.kitchen(), n);
  return MakeMazeEnvs(config.env(), n);
}

}  // namespace

StatusOr<std::unique_ptr<Env>> MakeEnv(const proto::TrainConfig& config) {
  SPIRL_ASSIGN_OR_RETURN(std::vector<std::unique_ptr<Env>> envs, MakeEnvs(config, 1));
  return std::move(envs.front());
}

StatusOr<std::unique_ptr<EnvBatch>> MakeEnvBatch(const proto::TrainConfig& config, int num_envs,
                                                 bool auto_reset) {
  SPIRL_ASSIGN_OR_RETURN(std::vector<std::unique_ptr<Env>> envs, MakeEnvs(config, num_envs));
  return std::make_unique<EnvBatch>(std::move(envs), auto_reset);
}

StatusOr<std::string> EpisodeScoreName(const proto::TrainConfig& config) {
  SPIRL_ASSIGN_OR_RETURN(std::string domain, config::TrainDomain(config));
  if (domain == config::kBlockStackDomain) return std::string("stacked_blocks");
  if (domain == config::kKitchenDomain) return std::string("subtasks_completed");
  return std::string();
}

StatusOr<std::unique_ptr<MazeEnv>> MakeMazeEnv(const proto::MazeEnvConfig& config) {
  SPIRL_ASSIGN_OR_RETURN(MazeEnvOptions options, MazeEnvOptionsFromConfig(config));
  SPIRL_ASSIGN_OR_RETURN(MazeLayout layout,
                         ResolveLayout(config.layout().empty() ? "target40" : config.layout()));
  return MazeEnv::Create(std::make_shared<const MazeLayout>(std::move(layout)), options);
}

StatusOr<std::unique_ptr<EnvBatch>> MakeMazeEnvBatch(const proto::MazeEnvConfig& config,
                                                     int num_envs) {
  if (num_envs < 1) return InvalidArgumentError("a maze env batch needs at least one environment");
  SPIRL_ASSIGN_OR_RETURN(std::vector<std::unique_ptr<Env>> envs, MakeMazeEnvs(config, num_envs));
  return std::make_unique<EnvBatch>(std::move(envs));
}

}  // namespace spirl::envs
