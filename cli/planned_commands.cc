// Subcommands that are declared (so `spirl --help` shows the whole product) but whose
// implementation lands with a later issue. Each says so and exits with kExitNotBuilt;
// a subcommand moves out of this file into its own *_command.cc when it is built.

#include <cstdio>
#include <memory>
#include <string>

#include "cli/command_registry.h"

namespace spirl::cli {
namespace {

std::function<int()> NotBuilt(CLI::App* app, const char* what) {
  auto config = std::make_shared<std::string>();
  app->add_option("config", *config, "Config file (.pbtxt)");
  return [config, name = app->get_name(), what] {
    std::fprintf(stderr, "spirl %s: not implemented yet (%s).\n", name.c_str(), what);
    return kExitNotBuilt;
  };
}

}  // namespace

SPIRL_REGISTER_COMMAND(replay, "replay", "Run the replay server daemon", 40,
                       [](CLI::App* a) { return NotBuilt(a, "distributed-service issue"); });
SPIRL_REGISTER_COMMAND(learner, "learner", "Run the learner daemon", 41,
                       [](CLI::App* a) { return NotBuilt(a, "distributed-service issue"); });
SPIRL_REGISTER_COMMAND(actor, "actor", "Run an actor daemon (a batch of environments)", 42,
                       [](CLI::App* a) { return NotBuilt(a, "distributed-service issue"); });
SPIRL_REGISTER_COMMAND(run, "run", "Launch replay, learner and actors locally on one config", 50,
                       [](CLI::App* a) { return NotBuilt(a, "distributed-service issue"); });

}  // namespace spirl::cli
