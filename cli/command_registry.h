#pragma once
// Subcommand registry for the `spirl` binary: each cli/*_command.cc registers one subcommand
// with a static SPIRL_REGISTER_COMMAND, so adding a command never touches main.cc.

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace spirl::cli {

// A subcommand: `setup` declares its flags on `app` and returns the action run when the
// subcommand is chosen; the action returns the process exit code.
struct Command {
  std::string name;
  std::string description;
  int order = 100;  // position in `spirl --help`; lower first
  std::function<std::function<int()>(CLI::App* app)> setup;
};

std::vector<Command>& CommandRegistry();

struct CommandRegistrar {
  explicit CommandRegistrar(Command command) { CommandRegistry().push_back(std::move(command)); }
};

// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;   // the job ran and failed (bad data, I/O, ...)
inline constexpr int kExitUsage = 2;     // bad flags or config
inline constexpr int kExitNotBuilt = 3;  // the subcommand is declared but not implemented yet

}  // namespace spirl::cli

#define SPIRL_REGISTER_COMMAND(ident, ...) \
  static ::spirl::cli::CommandRegistrar ident##_registrar(::spirl::cli::Command{__VA_ARGS__})
