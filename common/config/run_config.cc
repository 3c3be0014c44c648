#include "common/config/run_config.h"

#include "common/logging/logging.h"

namespace spirl::config {

void ValidateRunConfig(proto::RunConfig* config, ConfigErrors errors) {
  if (config->run_dir().empty()) config->set_run_dir(kDefaultRunDir);
  if (config->log_level().empty()) config->set_log_level(kDefaultLogLevel);
  if (config->threads() == 0) config->set_threads(1);
  errors.RequireInRange<uint32_t>("threads", config->threads(), 1, 2);
  if (!logging::ParseLogLevel(config->log_level()).ok()) {
    errors.Add("log_level", "must be one of " + std::string(logging::kLogLevelChoices) +
                                ", got \"" + config->log_level() + "\"");
  }
}

Status ValidateRunConfig(proto::RunConfig* config) {
  ConfigErrors errors;
  ValidateRunConfig(config, errors);
  return errors.ToStatus();
}

}  // namespace spirl::config
