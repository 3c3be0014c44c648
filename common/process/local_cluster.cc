#include "common/process/local_cluster.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "common/config/service_config.h"
#include "common/config/text_config.h"
#include "common/io/atomic_file.h"
#include "common/metrics/learning_curve_svg.h"
#include "common/metrics/metrics_table.h"
#include "common/net/endpoint_file.h"
#include "common/process/child_process.h"

namespace spirl::process {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr char kAnyLoopbackPort[] = "tcp://127.0.0.1:*";
constexpr milliseconds kStartTimeout{120000};
constexpr milliseconds kStopGrace{20000};

// One supervised daemon: how to start it and its current process.
struct Daemon {
  std::string name;  // "replay", "learner", "evaluator", "actor-0", ...
  std::function<std::vector<std::string>()> argv;  // rebuilt on every (re)start
  std::string log;
  std::string endpoint_file;  // empty: the daemon does not listen
  std::optional<ChildProcess> process;
  int restarts = 0;
  bool finished = false;  // exited 0 on its own: not restarted
};

std::string Tail(const std::string& path, size_t bytes) {
  auto text = io::ReadFile(path);
  if (!text.ok()) return "";
  return text->size() <= bytes ? *text : text->substr(text->size() - bytes);
}

// Starts `d`; if it listens, waits for its endpoint file while checking it is alive.
StatusOr<proto::Endpoints> Start(Daemon& d) {
  std::error_code ec;
  if (!d.endpoint_file.empty()) fs::remove(d.endpoint_file, ec);
  SPIRL_ASSIGN_OR_RETURN(ChildProcess child, ChildProcess::Start(d.argv(), d.log));
  d.process.emplace(std::move(child));
  if (d.endpoint_file.empty()) return proto::Endpoints();
  const auto deadline = Clock::now() + kStartTimeout;
  while (true) {
    auto endpoints = net::WaitForEndpointFile(d.endpoint_file, milliseconds(100));
    if (endpoints.ok()) return endpoints;
    if (endpoints.status().code() != StatusCode::kUnavailable) return endpoints.status();
    if (auto exit = d.process->Poll()) {
      return UnavailableError(d.name + " exited (" + exit->ToString() + ") before listening; " +
                              d.log + " ends:\n" + Tail(d.log, 1500));
    }
    if (Clock::now() >= deadline) {
      return UnavailableError(d.name + " did not start listening within " +
                              std::to_string(kStartTimeout.count() / 1000) + " s; see " + d.log);
    }
  }
}

std::optional<std::vector<double>> LastRow(const std::string& path,
                                           metrics::MetricsTable* table_out = nullptr) {
  auto table = metrics::ReadMetricsCsv(path);
  if (!table.ok() || table->rows.empty()) return std::nullopt;
  if (table_out != nullptr) *table_out = *table;
  return table->rows.back();
}

double Cell(const metrics::MetricsTable& t, const std::vector<double>& row,
            const std::string& column) {
  auto i = t.Find(column);
  return i ? row[*i] : std::nan("");
}

struct Progress {
  int64_t env_steps = 0, updates = 0, table_size = 0;
  double updates_per_s = 0;
  double success = std::nan(""), best = std::nan(""), first = std::nan("");
  int64_t first_updates = 0;
  int evaluations = 0;
};

Progress ReadProgress(const std::string& run_dir) {
  Progress p;
  metrics::MetricsTable learner;
  if (auto row = LastRow(run_dir + "/learner_metrics.csv", &learner)) {
    p.env_steps = static_cast<int64_t>(Cell(learner, *row, "env_steps"));
    p.updates = static_cast<int64_t>(Cell(learner, *row, "updates"));
    p.updates_per_s = Cell(learner, *row, "updates_per_s");
    const double size = Cell(learner, *row, "table_size");
    p.table_size = std::isfinite(size) ? static_cast<int64_t>(size) : 0;
  }
  auto eval = metrics::ReadMetricsCsv(run_dir + "/metrics.csv");
  if (eval.ok() && !eval->rows.empty()) {
    std::vector<double> success = eval->Column("success_rate");
    p.evaluations = static_cast<int>(success.size());
    p.success = success.back();
    p.first = success.front();
    const std::vector<double> updates = eval->Column("updates");
    if (!updates.empty() && std::isfinite(updates.front()))
      p.first_updates = static_cast<int64_t>(updates.front());
    for (double s : success) {
      if (std::isfinite(s)) p.best = std::isfinite(p.best) ? std::max(p.best, s) : s;
    }
  }
  return p;
}

void PrintProgress(std::FILE* out, double wall_s, const Progress& p, int64_t target, int restarts) {
  if (out == nullptr) return;
  std::fprintf(out,
               "[%6.0fs] env steps %lld / %lld | updates %lld (%.0f/s) | replay %lld | success %s "
               "(best %s) | "
               "restarts %d\n",
               wall_s, static_cast<long long>(p.env_steps), static_cast<long long>(target),
               static_cast<long long>(p.updates),
               std::isfinite(p.updates_per_s) ? p.updates_per_s : 0.0,
               static_cast<long long>(p.table_size),
               std::isfinite(p.success) ? std::to_string(p.success).substr(0, 4).c_str() : "-",
               std::isfinite(p.best) ? std::to_string(p.best).substr(0, 4).c_str() : "-", restarts);
  std::fflush(out);
}

std::string SummaryJson(const ClusterSummary& s) {
  char buf[1024];
  std::snprintf(buf, sizeof(buf),
                "{\n  \"run_dir\": \"%s\",\n  \"env_steps\": %lld,\n  \"updates\": %lld,\n  "
                "\"initial_success_rate\": %.4f,\n  \"initial_updates\": %lld,\n  "
                "\"final_success_rate\": %.4f,\n"
                "  \"best_success_rate\": %.4f,\n  \"evaluations\": %d,\n  \"wall_s\": %.1f,\n  "
                "\"restarts\": %d,\n"
                "  \"completed\": %s,\n  \"learning_curve\": \"%s\"\n}\n",
                s.run_dir.c_str(), static_cast<long long>(s.env_steps),
                static_cast<long long>(s.updates), s.initial_success_rate,
                static_cast<long long>(s.initial_updates), s.final_success_rate,
                s.best_success_rate, s.evaluations, s.wall_s, s.restarts,
                s.completed ? "true" : "false", s.learning_curve.c_str());
  return buf;
}

Status WriteCurve(const std::string& run_dir, const std::string& path) {
  auto eval = metrics::ReadMetricsCsv(run_dir + "/metrics.csv");
  if (!eval.ok()) return eval.status();
  std::vector<metrics::CurveSeries> series;
  series.push_back({"deterministic", eval->Column("env_steps"), eval->Column("success_rate")});
  if (eval->Find("success_rate_stochastic")) {
    series.push_back(
        {"stochastic", eval->Column("env_steps"), eval->Column("success_rate_stochastic")});
  }
  return metrics::WriteLearningCurveSvg(path, "spirl run: " + run_dir, "success rate", series);
}

}  // namespace

StatusOr<ClusterSummary> LocalCluster::Run(const LocalClusterOptions& options,
                                           const std::atomic<bool>* stop) {
  const auto started = Clock::now();
  auto wall = [&] { return std::chrono::duration<double>(Clock::now() - started).count(); };
  SPIRL_ASSIGN_OR_RETURN(proto::ServiceConfig config,
                         config::LoadServiceConfig(options.config_path));
  if (!options.run_dir.empty()) config.mutable_train()->mutable_run()->set_run_dir(options.run_dir);
  if (options.env_steps > 0) config.mutable_train()->set_env_steps(options.env_steps);
  if (options.actors > 0) config.mutable_launch()->set_actors(options.actors);
  const std::string run_dir = config.train().run().run_dir();
  std::error_code ec;
  for (const char* previous : {"/learner_checkpoint.spirlts", "/replay/checkpoint.spirlrb"}) {
    if (!options.resume && fs::exists(run_dir + previous, ec)) {
      return FailedPreconditionError(run_dir + " holds a previous run (" +
                                     std::string(previous + 1) +
                                     "); pass --resume to continue it or choose another --run-dir");
    }
  }
  for (const char* sub : {"", "/logs", "/endpoints"}) {
    fs::create_directories(run_dir + sub, ec);
    if (ec) return InternalError("cannot create " + run_dir + sub + ": " + ec.message());
  }
  const std::string config_file = run_dir + "/service_config.pbtxt";
  SPIRL_RETURN_IF_ERROR(config::SaveTextConfig(config_file, config));
  const std::string bin = options.spirl_binary;

  // Endpoints: first start asks the OS for ports; restarts reuse what was bound.
  std::string replay_bind = kAnyLoopbackPort, params_bind = kAnyLoopbackPort,
              snapshot_bind = kAnyLoopbackPort;
  proto::Endpoints live;
  bool learner_started_once = false;

  std::vector<std::unique_ptr<Daemon>> daemons;
  auto add = [&](std::string name, std::function<std::vector<std::string>()> argv, bool listens) {
    auto d = std::make_unique<Daemon>();
    d->log = run_dir + "/logs/" + name + ".log";
    if (listens) d->endpoint_file = run_dir + "/endpoints/" + name + ".pbtxt";
    d->name = std::move(name);
    d->argv = std::move(argv);
    daemons.push_back(std::move(d));
    return daemons.back().get();
  };
  Daemon* replay = add(
      "replay",
      [&] {
        return std::vector<std::string>{bin,
                                        "replay",
                                        config_file,
                                        "--bind",
                                        replay_bind,
                                        "--endpoint-file",
                                        run_dir + "/endpoints/replay.pbtxt"};
      },
      true);
  Daemon* learner = add(
      "learner",
      [&] {
        std::vector<std::string> argv{bin,
                                      "learner",
                                      config_file,
                                      "--replay",
                                      live.replay(),
                                      "--params-bind",
                                      params_bind,
                                      "--snapshot-bind",
                                      snapshot_bind,
                                      "--endpoint-file",
                                      run_dir + "/endpoints/learner.pbtxt"};
        // A learner restarted before its first checkpoint starts afresh: --resume would find
        // nothing to resume and stop the cluster.
        const bool has_checkpoint = fs::exists(run_dir + "/learner_checkpoint.spirlts");
        if (options.resume || (learner_started_once && has_checkpoint)) argv.push_back("--resume");
        return argv;
      },
      true);
  auto client_flags = [&](std::vector<std::string> argv) {
    for (const std::string& f : {std::string("--replay"), live.replay(), std::string("--params"),
                                 live.params(), std::string("--snapshot"), live.snapshot()}) {
      argv.push_back(f);
    }
    return argv;
  };
  std::vector<Daemon*> clients;
  if (!config.launch().no_evaluator()) {
    clients.push_back(add(
        "evaluator",
        [&, client_flags] {
          return client_flags({bin, "actor", config_file, "--eval"});
        },
        false));
  }
  for (uint32_t i = 0; i < config.launch().actors(); ++i) {
    clients.push_back(add(
        "actor-" + std::to_string(i),
        [&, client_flags, i] {
          return client_flags({bin, "actor", config_file, "--id", std::to_string(i)});
        },
        false));
  }

  auto stop_all = [&] {
    // Actors first (they stop producing), then the evaluator, the learner (it checkpoints),
    // and the replay last (it checkpoints what everyone sent).
    for (auto it = daemons.rbegin(); it != daemons.rend(); ++it) {
      Daemon& d = **it;
      if (d.process && d.process->running()) {
        ExitInfo e = d.process->Stop(kStopGrace);
        spdlog::info("{} stopped ({})", d.name, e.ToString());
      }
    }
  };

  auto start_or_fail = [&](Daemon& d) -> Status {
    auto endpoints = Start(d);
    if (!endpoints.ok()) return endpoints.status();
    if (&d == replay) {
      live.set_replay(net::ConnectableEndpoint(endpoints->replay()));
      replay_bind = endpoints->replay();
    } else if (&d == learner) {
      live.set_params(net::ConnectableEndpoint(endpoints->params()));
      live.set_snapshot(net::ConnectableEndpoint(endpoints->snapshot()));
      params_bind = endpoints->params();
      snapshot_bind = endpoints->snapshot();
      learner_started_once = true;
    }
    if (options.progress) {
      std::fprintf(options.progress, "[%6.0fs] %s started (pid %d)\n", wall(), d.name.c_str(),
                   d.process->pid());
      std::fflush(options.progress);
    }
    return OkStatus();
  };

  ClusterSummary summary;
  summary.run_dir = run_dir;
  Status failure;
  for (Daemon* d : {replay, learner}) {
    failure = start_or_fail(*d);
    if (!failure.ok()) break;
  }
  for (Daemon* d : clients) {
    if (!failure.ok()) break;
    failure = start_or_fail(*d);
  }
  auto next_progress = Clock::now() + options.progress_every;
  while (failure.ok()) {
    if (stop != nullptr && stop->load()) break;
    if (auto exit = learner->process->Poll(); exit && exit->ok()) {
      summary.completed = true;
      break;
    }
    for (auto& dp : daemons) {
      Daemon& d = *dp;
      if (d.finished) continue;
      auto exit = d.process->Poll();
      if (!exit) continue;
      if (exit->ok() && &d != replay && &d != learner) {
        d.finished = true;
        continue;
      }
      if (d.restarts >= static_cast<int>(config.launch().max_restarts())) {
        failure = InternalError(d.name + " crashed " + std::to_string(d.restarts + 1) +
                                " times (last: " + exit->ToString() + "); see " + d.log + ":\n" +
                                Tail(d.log, 1500));
        break;
      }
      ++d.restarts;
      ++summary.restarts;
      if (options.progress) {
        std::fprintf(options.progress, "[%6.0fs] %s ended (%s); restarting (%d of %u)\n", wall(),
                     d.name.c_str(), exit->ToString().c_str(), d.restarts,
                     config.launch().max_restarts());
        std::fflush(options.progress);
      }
      failure = start_or_fail(d);
      if (!failure.ok()) break;
    }
    if (Clock::now() >= next_progress) {
      PrintProgress(options.progress, wall(), ReadProgress(run_dir),
                    static_cast<int64_t>(config.train().env_steps()), summary.restarts);
      next_progress = Clock::now() + options.progress_every;
    }
    std::this_thread::sleep_for(milliseconds(100));
  }
  stop_all();
  if (!failure.ok()) return failure;

  const Progress final_progress = ReadProgress(run_dir);
  summary.env_steps = final_progress.env_steps;
  summary.updates = final_progress.updates;
  summary.evaluations = final_progress.evaluations;
  summary.final_success_rate = std::isfinite(final_progress.success) ? final_progress.success : 0.0;
  summary.initial_success_rate = std::isfinite(final_progress.first) ? final_progress.first : 0.0;
  summary.initial_updates = final_progress.first_updates;
  summary.best_success_rate = std::isfinite(final_progress.best) ? final_progress.best : 0.0;
  summary.wall_s = wall();
  if (summary.evaluations > 0) {
    summary.learning_curve = run_dir + "/learning_curve.svg";
    if (Status s = WriteCurve(run_dir, summary.learning_curve); !s.ok()) {
      spdlog::warn("no learning curve: {}", s.ToString());
      summary.learning_curve.clear();
    }
  }
  SPIRL_RETURN_IF_ERROR(io::WriteFileAtomically(run_dir + "/summary.json", SummaryJson(summary)));
  return summary;
}

}  // namespace spirl::process
