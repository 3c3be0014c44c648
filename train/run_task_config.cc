#include "train/run_task_config.h"

#include <filesystem>

#include "common/config/text_config.h"
#include "common/config/train_config.h"
#include "common/io/atomic_file.h"
#include "proto/service.pb.h"
#include "train/policy_export.h"

namespace spirl::train {

std::string RunConfigPath(const std::string& run_dir) {
  std::error_code ec;
  const std::string service = run_dir + "/service_config.pbtxt";
  if (!std::filesystem::exists(run_dir + "/config.pbtxt", ec) &&
      std::filesystem::exists(service, ec))
    return service;
  return run_dir + "/config.pbtxt";
}

StatusOr<proto::TrainConfig> LoadTrainConfigOf(const std::string& path) {
  SPIRL_ASSIGN_OR_RETURN(std::string text, io::ReadFile(path));
  auto train = config::ParseTextConfig<proto::TrainConfig>(text, path);
  if (train.ok()) return train;
  auto service = config::ParseTextConfig<proto::ServiceConfig>(text, path);
  if (service.ok() && service->has_train()) return service->train();
  // Neither: both parsers' errors, each naming its line.
  return InvalidArgumentError(
      train.status().message() + "; read as a ServiceConfig: " +
      (service.ok() ? path + " has no train section" : std::string(service.status().message())));
}

StatusOr<proto::TrainConfig> LoadValidatedTrainConfig(const std::string& config_path,
                                                      const std::string& run_dir) {
  SPIRL_ASSIGN_OR_RETURN(proto::TrainConfig config, LoadTrainConfigOf(config_path));
  if (!run_dir.empty()) config = ResolveRunRelativeModelPaths(run_dir, std::move(config));
  SPIRL_RETURN_IF_ERROR(config::ValidateTrainConfig(&config).WithContext(config_path));
  return config;
}

}  // namespace spirl::train
