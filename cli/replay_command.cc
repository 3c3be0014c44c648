// `spirl replay CONFIG`: the replay daemon of the distributed service
// (replay/server/replay_server.h): actors insert acked, sequenced batches, learners draw
// rate-limited, pipelined samples; checkpoints every replay.checkpoint_every_s and at exit.

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "cli/command_registry.h"
#include "common/config/service_config.h"
#include "common/logging/logging.h"
#include "common/malloc_tuning.h"
#include "common/model/actor_models.h"
#include "common/net/endpoint_file.h"
#include "env_spec/env_spec.h"
#include "replay/server/replay_server.h"

namespace spirl::cli {
namespace {

std::atomic<bool> g_replay_stop{false};
void OnReplaySignal(int) { g_replay_stop.store(true); }

struct ReplayFlags {
  std::string config_path, bind, endpoint_file, run_dir, env_spec;
  bool insecure = false;
};

// "OBS,ACTION,HORIZON" -> EnvSpec. Errors name the text.
StatusOr<proto::EnvSpec> ParseEnvSpec(const std::string& text) {
  unsigned long long v[3] = {0, 0, 0};
  char tail = 0;
  if (std::sscanf(text.c_str(), "%llu,%llu,%llu%c", &v[0], &v[1], &v[2], &tail) != 3 || v[0] == 0 ||
      v[1] == 0 || v[2] == 0 || v[0] > (1u << 16) || v[1] > (1u << 16) || v[2] > (1u << 16)) {
    return InvalidArgumentError("--env-spec '" + text +
                                "' must be OBS_DIM,ACTION_DIM,HORIZON (positive integers)");
  }
  proto::EnvSpec spec;
  spec.set_obs_dim(static_cast<uint32_t>(v[0]));
  spec.set_action_dim(static_cast<uint32_t>(v[1]));
  spec.set_horizon(static_cast<uint32_t>(v[2]));
  return spec;
}

// The spec the actors and the learner of this config declare, derived as they derive it:
// the task's observation size, and the skill model's latent size and horizon (or the
// environment's action size and 1 for flat methods).
StatusOr<proto::EnvSpec> DeriveEnvSpec(const proto::TrainConfig& train) {
  SPIRL_ASSIGN_OR_RETURN(envs::EnvSpec task, envs::EnvSpecFor(train));
  SPIRL_ASSIGN_OR_RETURN(model::ActorModels models,
                         model::BuildActorModels(train, task.observation, task.action.dim));
  return models.env_spec;
}

std::string SpecText(const proto::EnvSpec& s) {
  return std::to_string(s.obs_dim()) + "," + std::to_string(s.action_dim()) + "," +
         std::to_string(s.horizon());
}

int RunReplay(const ReplayFlags& flags) {
  // The replay holds messages, not GEMM buffers: give a burst's memory back.
  TuneMallocForServing();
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
  // The spec is pinned: --env-spec, else replay.env_spec, else derived from the config.
  if (!flags.env_spec.empty()) {
    auto spec = ParseEnvSpec(flags.env_spec);
    if (!spec.ok()) {
      std::fprintf(stderr, "spirl replay: %s\n", spec.status().ToString().c_str());
      return kExitUsage;
    }
    *config.mutable_replay()->mutable_env_spec() = *spec;
  } else if (!config.replay().has_env_spec()) {
    auto spec = DeriveEnvSpec(config.train());
    if (spec.ok()) {
      *config.mutable_replay()->mutable_env_spec() = *spec;
      spdlog::info("env spec {} (obs_dim,action_dim,horizon) derived from the config",
                   SpecText(*spec));
    } else {
      spdlog::warn(
          "cannot derive the env spec from the config ({}); it is not pinned, so the first actor "
          "or "
          "learner fixes it: set replay.env_spec or pass --env-spec OBS,ACTION,HORIZON",
          spec.status().ToString());
    }
  }
  // Handlers before binding, so a signal during start-up still stops cleanly.
  std::signal(SIGINT, OnReplaySignal);
  std::signal(SIGTERM, OnReplaySignal);
  // Two ZeroMQ I/O threads: one client's flood being read off its socket does not hold up
  // another's message behind it.
  static zmq::context_t* context = new zmq::context_t(2);  // outlives the server's sockets
  replay::ReplayServerOptions options;
  options.context = context;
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
  std::printf(
      "{\"endpoint\":\"%s\",\"size\":%llu,\"inserted_transitions\":%llu,\"sampled_transitions\":%"
      "llu,"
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
    replay, "replay",
    "The replay daemon: acked inserts from actors, rate-limited samples for the learner", 40,
    [](CLI::App* app) {
      auto flags = std::make_shared<ReplayFlags>();
      app->add_option("config", flags->config_path,
                      "ServiceConfig (.pbtxt), the file every daemon of the run loads")
          ->required()
          ->check(CLI::ExistingFile);
      app->add_option("--bind", flags->bind,
                      "Override replay.bind (ROUTER; default tcp://127.0.0.1:7460; tcp://HOST:* "
                      "picks a free port)");
      app->add_option(
          "--endpoint-file", flags->endpoint_file,
          "Write the bound endpoint (spirl.proto.Endpoints, text: replay) here once listening");
      app->add_option("--run-dir", flags->run_dir,
                      "Override train.run.run_dir (where the checkpoint lives)");
      app->add_option("--env-spec", flags->env_spec,
                      "Pin the EnvSpec as OBS_DIM,ACTION_DIM,HORIZON (overrides replay.env_spec; "
                      "default: derived "
                      "from the config's task and pretrained models)");
      app->add_flag("--insecure", flags->insecure,
                    "Allow binding a non-loopback address without CURVE (security.insecure)");
      app->footer(
          "Table: train.replay_capacity items (FIFO eviction), replay.sampler uniform or "
          "prioritized,\n"
          "samples_per_insert / min_size_to_sample / error_buffer rate limiting "
          "(docs/protocol.md).\n"
          "Restores <run_dir>/replay/checkpoint.spirlrb when present (a corrupt one is refused, "
          "exit 1) and\n"
          "replays the insert log after it (inserts-N.spirlwal); writes it every "
          "replay.checkpoint_every_s\n"
          "seconds and at exit. Acks are durable (insert log, fsync per group) unless "
          "replay.durable_acks\n"
          "is false. Queued bytes are bounded by replay.max_queued_bytes. Logs stats every 10 s.\n"
          "Ctrl-C / SIGTERM: final checkpoint, a JSON summary line on stdout, exit 0.");
      return [flags] { return RunReplay(*flags); };
    });

}  // namespace spirl::cli
