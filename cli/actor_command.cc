// `spirl actor CONFIG [--id N] [--eval]`: one actor (or the evaluator) of the distributed
// service (actor/service/actor_daemon.h, evaluator.h). Flag parsing only.

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <string>
#include <thread>

#include "actor/service/actor_daemon.h"
#include "actor/service/evaluator.h"
#include "cli/command_registry.h"
#include "common/config/service_config.h"
#include "common/logging/logging.h"

namespace spirl::cli {
namespace {

// SIGINT and SIGTERM are blocked in every thread (ZeroMQ's included, so no wait is
// interrupted) and taken by one watcher thread that raises the stop flag; the destructor
// wakes it with SIGUSR1 and joins it.
class SignalWatcher {
 public:
  SignalWatcher() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    sigaddset(&set_, SIGUSR1);
    pthread_sigmask(SIG_BLOCK, &set_, nullptr);
    thread_ = std::thread([this] {
      int signal = 0;
      while (sigwait(&set_, &signal) == 0) {
        if (signal == SIGUSR1) return;
        stop_.store(true);
      }
    });
  }
  ~SignalWatcher() {
    pthread_kill(thread_.native_handle(), SIGUSR1);
    thread_.join();
  }
  const std::atomic<bool>& stop() const { return stop_; }

 private:
  sigset_t set_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

struct ActorFlags {
  std::string config_path, replay, params, snapshot, run_dir;
  int id = 0;
  bool eval = false;
  uint64_t max_env_steps = 0;
};

int RunActor(const ActorFlags& flags) {
  auto loaded = config::LoadServiceConfig(flags.config_path);
  if (!loaded.ok()) {
    std::fprintf(stderr, "spirl actor: %s\n", loaded.status().ToString().c_str());
    return kExitUsage;
  }
  proto::ServiceConfig config = *loaded;
  if (!flags.replay.empty()) config.mutable_actor()->set_replay(flags.replay);
  if (!flags.params.empty()) config.mutable_actor()->set_params(flags.params);
  if (!flags.snapshot.empty()) config.mutable_actor()->set_snapshot(flags.snapshot);
  if (!flags.run_dir.empty()) config.mutable_train()->mutable_run()->set_run_dir(flags.run_dir);
  const std::string component = flags.eval ? "evaluator" : "actor-" + std::to_string(flags.id);
  const std::string& level = config.train().run().log_level();
  if (Status s = logging::InitLogging(level.empty() ? "info" : level, component); !s.ok()) {
    std::fprintf(stderr, "spirl actor: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  SignalWatcher signals;  // before any socket exists, so ZeroMQ's threads inherit the mask
  Status result;
  if (flags.eval) {
    auto evaluator = actor::Evaluator::Create(actor::EvaluatorOptions{.config = config});
    if (!evaluator.ok()) {
      std::fprintf(stderr, "spirl actor --eval: %s\n", evaluator.status().ToString().c_str());
      return evaluator.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
    }
    result = (*evaluator)->Run(signals.stop());
  } else {
    auto daemon = actor::ActorDaemon::Create(actor::ActorDaemonOptions{
        .config = config, .index = flags.id, .max_env_steps = flags.max_env_steps});
    if (!daemon.ok()) {
      std::fprintf(stderr, "spirl actor: %s\n", daemon.status().ToString().c_str());
      return daemon.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
    }
    result = (*daemon)->Run(signals.stop());
  }
  if (!result.ok()) {
    std::fprintf(stderr, "spirl actor (%s): %s\n", component.c_str(), result.ToString().c_str());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    actor, "actor",
    "One actor (env batch -> policy -> decoder -> replay) or, with --eval, the evaluator", 42,
    [](CLI::App* app) {
      auto flags = std::make_shared<ActorFlags>();
      app->add_option("config", flags->config_path,
                      "ServiceConfig (.pbtxt) shared by every daemon of the run")
          ->required()
          ->check(CLI::ExistingFile);
      app->add_option("--id", flags->id,
                      "Actor index N: client id \"actor-N\" and its seed stream (default 0)")
          ->check(CLI::NonNegativeNumber);
      app->add_flag("--eval", flags->eval,
                    "Run the evaluator instead (client id \"evaluator\"): no inserts; evaluates "
                    "snapshots every "
                    "actor.eval_every_updates learner updates");
      app->add_option("--replay", flags->replay,
                      "Replay endpoint (overrides actor.replay; unused with --eval)");
      app->add_option("--params", flags->params,
                      "Learner PUB endpoint for snapshots (overrides actor.params)");
      app->add_option("--snapshot", flags->snapshot,
                      "Learner snapshot ROUTER endpoint (overrides actor.snapshot)");
      app->add_option("--run-dir", flags->run_dir,
                      "Override train.run.run_dir (where --eval writes its files)");
      app->add_option(
          "--max-env-steps", flags->max_env_steps,
          "Stop after this many low-level environment steps (default: until SIGINT/SIGTERM)");
      app->footer(
          "An actor waits for the replay's handshake and the learner's first snapshot, then steps "
          "actor.envs\n"
          "environments and sends actor.batch_transitions transitions per acknowledged insert "
          "batch. It stops\n"
          "stepping while actor.max_pending_batches are unacknowledged. Exit 0 after a clean stop "
          "(SIGINT,\n"
          "SIGTERM or --max-env-steps), 1 with the reason when the replay refuses it or a daemon "
          "error occurs,\n"
          "2 for a bad config.\n"
          "--eval writes <run_dir>/metrics.csv (env_steps, updates, success_rate, return,\n"
          "success_rate_stochastic, return_stochastic, policy_version, wall_s) and "
          "<run_dir>/eval_summary.json.");
      return [flags] { return RunActor(*flags); };
    });

}  // namespace spirl::cli
