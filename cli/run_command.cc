// `spirl run CONFIG`: the local cluster. Starts replay, learner, evaluator and actors of one
// service config as separate processes on this machine and supervises them
// (common/process/local_cluster.h); Ctrl-C stops them all cleanly.

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cli/command_registry.h"
#include "common/logging/logging.h"
#include "common/process/local_cluster.h"

namespace spirl::cli {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop.store(true); }

int RunCluster(const process::LocalClusterOptions& flags) {
  if (Status s = logging::InitLogging("info", "run"); !s.ok()) {
    std::fprintf(stderr, "spirl run: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  process::LocalClusterOptions options = flags;
  std::error_code ec;
  options.spirl_binary = std::filesystem::read_symlink("/proc/self/exe", ec).string();
  if (ec) {
    std::fprintf(stderr, "spirl run: cannot find my own executable: %s\n", ec.message().c_str());
    return kExitFailure;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  auto summary = process::LocalCluster::Run(options, &g_stop);
  if (!summary.ok()) {
    std::fprintf(stderr, "spirl run: %s\n", summary.status().ToString().c_str());
    const StatusCode code = summary.status().code();
    return code == StatusCode::kInvalidArgument || code == StatusCode::kFailedPrecondition
               ? kExitUsage
               : kExitFailure;
  }
  std::printf(
      "{\"run_dir\":\"%s\",\"env_steps\":%lld,\"updates\":%lld,\"initial_success_rate\":%.3f,"
      "\"initial_updates\":%lld,\"final_success_rate\":%.3f,"
      "\"best_success_rate\":%.3f,\"wall_s\":%.0f,\"completed\":%s,\"learning_curve\":\"%s\"}\n",
      summary->run_dir.c_str(), static_cast<long long>(summary->env_steps),
      static_cast<long long>(summary->updates), summary->initial_success_rate,
      static_cast<long long>(summary->initial_updates), summary->final_success_rate,
      summary->best_success_rate, summary->wall_s, summary->completed ? "true" : "false",
      summary->learning_curve.c_str());
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    run, "run", "Launch replay, learner, evaluator and actors locally on one config", 50,
    [](CLI::App* app) {
      auto flags = std::make_shared<process::LocalClusterOptions>();
      app->add_option("config", flags->config_path,
                      "Service config (.pbtxt), e.g. deploy/configs/service_demo_spirl.pbtxt")
          ->required();
      app->add_option("--run-dir", flags->run_dir, "Run directory (overrides train.run.run_dir)");
      app->add_option("--actors", flags->actors,
                      "Actor processes (overrides launch.actors; default 2)");
      app->add_option("--env-steps", flags->env_steps,
                      "Environment steps after warm-up (overrides train.env_steps)");
      app->add_flag("--resume", flags->resume,
                    "Continue the run in the run directory (learner --resume, replay restore)");
      app->footer(
          "Daemons listen on loopback ports the OS picks. Writes <run_dir>/{service_config.pbtxt, "
          "logs/, metrics.csv,\n"
          "learner_metrics.csv, learning_curve.svg, summary.json}. Ctrl-C stops every daemon "
          "cleanly (checkpoints).");
      return std::function<int()>([flags] { return RunCluster(*flags); });
    });

}  // namespace spirl::cli
