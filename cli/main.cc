// spirl: one binary, one subcommand per job (collect, pretrain, train, replay, learner, actor,
// run, ...). This file only assembles the registered subcommands and dispatches.

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>

#include "cli/command_registry.h"
#include "common/malloc_tuning.h"

namespace spirl::cli {

std::vector<Command>& CommandRegistry() {
  static std::vector<Command> registry;
  return registry;
}

}  // namespace spirl::cli

int main(int argc, char** argv) {
  spirl::TuneMallocForNumerics();
  CLI::App app{
      "spirl: skill-prior reinforcement learning (SPiRL) as a distributed actor-learner service.\n"
      "Offline: `spirl collect` makes a dataset, `spirl pretrain` learns skills and a skill "
      "prior.\n"
      "Online: `spirl replay`, `spirl learner` and `spirl actor` run the distributed SAC service;\n"
      "`spirl run CONFIG` launches all of them as processes on this machine."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "spirl 0.1.0");

  auto& commands = spirl::cli::CommandRegistry();
  std::stable_sort(commands.begin(), commands.end(),
                   [](const auto& a, const auto& b) { return a.order < b.order; });
  std::function<int()> action;
  for (auto& command : commands) {
    CLI::App* sub = app.add_subcommand(command.name, command.description);
    auto run = command.setup(sub);
    sub->callback([run, &action] { action = run; });
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (!action) return spirl::cli::kExitUsage;
  return action();
}
