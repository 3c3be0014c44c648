// `spirl replay CONFIG`: the replay daemon of the distributed service
// (replay/server/replay_server.h): actors insert acked, sequenced batches, learners draw
// rate-limited, pipelined samples; checkpoints every replay.checkpoint_every_s and at exit.

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include <spdlog/spdlog.h>

#include "cli/command_registry.h"
#include "common/config/service_config.h"
#include "common/logging/logging.h"
#include "common/net/endpoint_file.h"
#include "replay/server/replay_server.h"

namespace spirl::cli {
namespace {

std::atomic<bool> g_replay_stop{false};
void OnReplaySignal(int) { g_replay_stop.store(true); }

struct ReplayFlags {
  std::string config_path, bind, endpoint_file, run_dir;
  bool insecure = false;
};

int RunReplay(const ReplayFlags& flags) {
  auto loaded = config::LoadServiceConfig(flags.config_path);
  if (!loaded.ok()) {
    std::fprintf(stderr, "spirl replay: %s\n", loaded.status().ToString().c_str());
    return kExitUsage;
  }
  proto::ServiceConfig config = *std::move(loaded);
  if (flags.insecure) config.mutable_security()->set_insecure(true);
  const std::string& level = config.train().run().log_level();
  if (Status s = logging::InitLogging(level.empty() ? "info" : level, "replay"); !s.ok()) {
    std::fprintf(stderr, "spirl replay: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  // Handlers before binding, so a signal during start-up still stops cleanly.
  std::signal(SIGINT, OnReplaySignal);
  std::signal(SIGTERM, OnReplaySignal);
  replay::ReplayServerOptions options;
  options.bind = flags.bind;
  options.run_dir = flags.run_dir;
  options.session_idle_timeout = std::chrono::seconds(config.replay().session_idle_timeout_s());
  auto server = replay::ReplayServer::Create(config, options);
  if (!server.ok()) {
    std::fprintf(stderr, "spirl replay: %s\n", server.status().ToString().c_str());
    return server.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
  }
  auto endpoint = (*server)->Start();
  if (!endpoint.ok()) {
    std::fprintf(stderr, "spirl replay: %s\n", endpoint.status().ToString().c_str());
    return endpoint.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
  }
  if (!flags.endpoint_file.empty()) {
    proto::Endpoints endpoints;
    endpoints.set_replay(net::ConnectableEndpoint(*endpoint));
    if (Status s = net::WriteEndpointFile(flags.endpoint_file, endpoints); !s.ok()) {
      std::fprintf(stderr, "spirl replay: %s\n", s.ToString().c_str());
      (void)(*server)->Stop();
      return kExitFailure;
    }
  }
  while (!g_replay_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  spdlog::info("signal received, stopping");
  const Status stopped = (*server)->Stop();
  const proto::Stats stats = (*server)->GetStats();
  std::printf("{\"endpoint\":\"%s\",\"size\":%llu,\"inserted_transitions\":%llu,\"sampled_transitions\":%llu,"
              "\"checkpoints\":%llu,\"checkpoint\":\"%s\"}\n",
              endpoint->c_str(), static_cast<unsigned long long>(stats.size()),
              static_cast<unsigned long long>(stats.inserted_transitions()),
              static_cast<unsigned long long>(stats.sampled_transitions()),
              static_cast<unsigned long long>(stats.checkpoints()), (*server)->checkpoint_path().c_str());
  std::fflush(stdout);
  if (!stopped.ok()) {
    std::fprintf(stderr, "spirl replay: final checkpoint failed: %s\n", stopped.ToString().c_str());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    replay, "replay", "The replay daemon: acked inserts from actors, rate-limited samples for the learner", 40,
    [](CLI::App* app) {
      auto flags = std::make_shared<ReplayFlags>();
      app->add_option("config", flags->config_path, "ServiceConfig (.pbtxt), the file every daemon of the run loads")
          ->required()
          ->check(CLI::ExistingFile);
      app->add_option("--bind", flags->bind,
                      "Override replay.bind (ROUTER; default tcp://127.0.0.1:7460; tcp://HOST:* picks a free port)");
      app->add_option("--endpoint-file", flags->endpoint_file,
                      "Write the bound endpoint (spirl.proto.Endpoints, text: replay) here once listening");
      app->add_option("--run-dir", flags->run_dir, "Override train.run.run_dir (where the checkpoint lives)");
      app->add_flag("--insecure", flags->insecure,
                    "Allow binding a non-loopback address without CURVE (security.insecure)");
      app->footer(
          "Table: train.replay_capacity items (FIFO eviction), replay.sampler uniform or prioritized,\n"
          "samples_per_insert / min_size_to_sample / error_buffer rate limiting (docs/protocol.md).\n"
          "Restores <run_dir>/replay/checkpoint.spirlrb when present (a corrupt one is refused, exit 1);\n"
          "writes it every replay.checkpoint_every_s seconds and at exit. Logs stats every 10 s.\n"
          "Ctrl-C / SIGTERM: final checkpoint, a JSON summary line on stdout, exit 0.");
      return [flags] { return RunReplay(*flags); };
    });

}  // namespace spirl::cli
