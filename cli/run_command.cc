// `spirl run CONFIG`: the local cluster launcher (replay, learner, evaluator and actors as
// separate processes). Not built yet; it lands with the distributed-service issue.

#include <cstdio>
#include <memory>
#include <string>

#include "cli/command_registry.h"

namespace spirl::cli {

SPIRL_REGISTER_COMMAND(run, "run", "Launch replay, learner and actors locally on one config", 50, [](CLI::App* app) {
  auto config = std::make_shared<std::string>();
  app->add_option("config", *config, "Config file (.pbtxt)");
  return std::function<int()>([] {
    std::fprintf(stderr, "spirl run: not implemented yet (distributed-service issue).\n");
    return kExitNotBuilt;
  });
});

}  // namespace spirl::cli
