#include "train/run_task_config.h"

#include <filesystem>

#include "common/config/text_config.h"
#include "proto/service.pb.h"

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
  auto train = config::LoadTextConfig<proto::TrainConfig>(path);
  if (train.ok()) return train;
  auto service = config::LoadTextConfig<proto::ServiceConfig>(path);
  if (service.ok() && service->has_train()) return service->train();
  return train.status();
}

}  // namespace spirl::train
