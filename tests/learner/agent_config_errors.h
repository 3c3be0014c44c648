#pragma once
// Test helper for the agent options' refusals: what config::ResolveSacAgentConfig says of an
// agent config of `method` with `edit` applied, as Status::ToString ("OK" when it is valid).

#include <functional>
#include <string>

#include "common/config/config_errors.h"
#include "common/config/train_config.h"
#include "proto/sac.pb.h"

namespace spirl::learner::testing {

inline std::string AgentConfigErrors(proto::SacMethod method,
                                     const std::function<void(proto::SacAgentConfig*)>& edit) {
  proto::SacAgentConfig c;
  c.set_method(method);
  edit(&c);
  config::ConfigErrors errors;
  config::ResolveSacAgentConfig(&c, errors);
  return errors.ToStatus().ToString();
}

}  // namespace spirl::learner::testing
