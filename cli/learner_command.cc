// `spirl learner CONFIG`: the learner daemon of the distributed service
// (learner/service/learner_daemon.h): prefetched replay batches -> SAC updates -> parameter
// snapshots for the actors, with checkpoints and --resume.

#include <pthread.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <thread>

#include "cli/command_registry.h"
#include "common/config/service_config.h"
#include "common/logging/logging.h"
#include "learner/service/learner_daemon.h"

namespace spirl::cli {
namespace {

// Sets `*stop` on SIGINT / SIGTERM. The signals are blocked in every thread (ZeroMQ's
// included, so construct this before any socket) and taken by one owned thread with
// sigtimedwait: a signal never interrupts a ZeroMQ poll, whose EINTR cppzmq throws.
class StopOnSignals {
 public:
  explicit StopOnSignals(std::atomic<bool>* stop) {
    sigemptyset(&signals_);
    sigaddset(&signals_, SIGINT);
    sigaddset(&signals_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals_, nullptr);
    thread_ = std::thread([this, stop] {
      const timespec tick{0, 100'000'000};
      while (!done_.load()) {
        if (sigtimedwait(&signals_, nullptr, &tick) > 0) stop->store(true);
      }
    });
  }
  ~StopOnSignals() {
    done_.store(true);
    thread_.join();
  }

 private:
  sigset_t signals_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

struct LearnerFlags {
  std::string config_path, replay, params_bind, snapshot_bind, endpoint_file, run_dir;
  bool resume = false;
  bool insecure = false;
  uint32_t threads = 0;
};

int RunLearner(const LearnerFlags& flags) {
  std::atomic<bool> stop{false};
  StopOnSignals signals(&stop);
  auto loaded = config::LoadServiceConfig(flags.config_path);
  if (!loaded.ok()) {
    std::fprintf(stderr, "spirl learner: %s\n", loaded.status().ToString().c_str());
    return kExitUsage;
  }
  proto::ServiceConfig config = *std::move(loaded);
  if (!flags.replay.empty()) config.mutable_learner()->set_replay(flags.replay);
  if (!flags.params_bind.empty()) config.mutable_learner()->set_params_bind(flags.params_bind);
  if (!flags.snapshot_bind.empty())
    config.mutable_learner()->set_snapshot_bind(flags.snapshot_bind);
  if (flags.insecure) config.mutable_security()->set_insecure(true);
  if (!flags.run_dir.empty()) config.mutable_train()->mutable_run()->set_run_dir(flags.run_dir);
  if (flags.threads > 0) config.mutable_train()->mutable_run()->set_threads(flags.threads);
  const std::string& level = config.train().run().log_level();
  if (Status s = logging::InitLogging(level.empty() ? "info" : level, "learner"); !s.ok()) {
    std::fprintf(stderr, "spirl learner: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  learner::LearnerDaemonOptions options;
  options.resume = flags.resume;
  options.endpoint_file = flags.endpoint_file;
  auto daemon = learner::LearnerDaemon::Create(config, options);
  if (!daemon.ok()) {
    std::fprintf(stderr, "spirl learner: %s\n", daemon.status().ToString().c_str());
    return daemon.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
  }
  auto result = (*daemon)->Run(&stop);
  if (!result.ok()) {
    std::fprintf(stderr, "spirl learner: %s\n", result.status().ToString().c_str());
    return kExitFailure;
  }
  std::printf(
      "{\"run_dir\":\"%s\",\"env_steps\":%lld,\"updates\":%lld,\"version\":%llu,\"stopped\":%s}\n",
      (*daemon)->config().train().run().run_dir().c_str(),
      static_cast<long long>(result->env_steps), static_cast<long long>(result->updates),
      static_cast<unsigned long long>(result->version), result->budget_reached ? "false" : "true");
  std::fflush(stdout);
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    learner, "learner", "The learner daemon: replay batches -> SAC updates -> parameter snapshots",
    41, [](CLI::App* app) {
      auto flags = std::make_shared<LearnerFlags>();
      app->add_option("config", flags->config_path,
                      "ServiceConfig (.pbtxt), the file every daemon of the run loads")
          ->required()
          ->check(CLI::ExistingFile);
      app->add_flag(
          "--resume", flags->resume,
          "Continue from <run_dir>/learner_checkpoint.spirlts (updates, snapshot version, env-step "
          "offset); the config's fingerprint must match");
      app->add_option("--replay", flags->replay, "Override learner.replay (the replay's endpoint)");
      app->add_option(
          "--params-bind", flags->params_bind,
          "Override learner.params_bind (PUB for snapshots; tcp://HOST:* picks a free port)");
      app->add_option("--snapshot-bind", flags->snapshot_bind,
                      "Override learner.snapshot_bind (ROUTER answering SnapshotRequest; "
                      "tcp://HOST:* picks a port)");
      app->add_option("--endpoint-file", flags->endpoint_file,
                      "Write the bound endpoints (spirl.proto.Endpoints, text: params, snapshot) "
                      "here once listening");
      app->add_option("--run-dir", flags->run_dir, "Override train.run.run_dir");
      app->add_option("--threads", flags->threads,
                      "Override train.run.threads: 1 or 2 threads for the SAC update (2 fits "
                      "the critics in two halves in parallel; same results; default 1)")
          ->check(CLI::Range(1, 2));
      app->add_flag("--insecure", flags->insecure,
                    "Allow binding non-loopback addresses without CURVE (security.insecure)");
      app->footer(
          "Trains until train.env_steps environment steps after warm-up (the replay's "
          "inserted_env_steps\n"
          "minus those inserted before the first update), one update per batch. Publishes a "
          "snapshot every\n"
          "learner.publish_every updates (version 1 = the prior-initialised policy, served from "
          "start).\n"
          "Writes <run_dir>/learner_metrics.csv, learner_checkpoint.spirlts (every "
          "learner.checkpoint_every\n"
          "updates and at exit) and, at the budget, agent.spirlts. Prints a JSON line at the end.\n"
          "Ctrl-C / SIGTERM: checkpoint and exit 0; --resume continues.");
      return [flags] { return RunLearner(*flags); };
    });

}  // namespace spirl::cli
