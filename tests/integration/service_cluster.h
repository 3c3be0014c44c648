#pragma once
// Test support for the integration tests: a tiny pretrained skill model, a small service
// config, daemons started as real `spirl` processes on ports the OS picks, a stats client,
// and waiting on conditions with deadlines (never sleeping as synchronisation).

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "collect/maze_collector.h"
#include "collect/maze_dataset_meta.h"
#include "common/config/service_config.h"
#include "common/config/text_config.h"
#include "common/dataset/dataset_writer.h"
#include "common/io/temp_dir.h"
#include "common/net/endpoint_file.h"
#include "common/net/protocol.h"
#include "common/net/socket.h"
#include "common/process/child_process.h"
#include "learner/pretrain/pretrainer.h"

namespace spirl::integration {

using process::ExitInfo;
using std::chrono::milliseconds;

// Polls `condition` every 20 ms until it holds or `timeout` passes; returns whether it held.
inline bool WaitUntil(const std::function<bool()>& condition, milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(milliseconds(20));
  }
  return true;
}

// Collects a small maze dataset and pretrains a small skill model into `dir`/skills.
inline void MakeSkillModel(const io::TempDirectory& dir) {
  collect::MazeCollectOptions collect;
  collect.num_episodes = 100;
  collect.seed = 3;
  const std::string data = dir.File("maze.spirlds");
  auto writer = dataset::DatasetWriter::Create(data, collect::MazeDatasetHeader(collect));
  ASSERT_TRUE(writer.ok()) << writer.status().ToString();
  auto summary = collect::CollectMazeEpisodes(
      collect, [&](const dataset::Episode& e) { return (*writer)->Append(e); });
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  ASSERT_TRUE((*writer)->Close().ok());
  proto::PretrainConfig pretrain;
  pretrain.set_dataset(data);
  pretrain.mutable_run()->set_run_dir(dir.File("skills"));
  pretrain.mutable_run()->set_log_level("warn");
  pretrain.mutable_model()->set_hidden(32);
  pretrain.mutable_model()->set_prior_layers(2);
  pretrain.set_steps(200);
  pretrain.set_batch_size(32);
  pretrain.set_log_every(100);
  pretrain.set_validation_every(200);
  pretrain.set_checkpoint_every(200);
  auto trainer = learner::Pretrainer::Create(pretrain, false);
  ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
  ASSERT_TRUE((*trainer)->Run().ok());
}

// A service config small enough for 2 shared cores: fast updates, frequent checkpoints.
inline proto::ServiceConfig SmallServiceConfig(const std::string& run_dir,
                                               const std::string& skill_model) {
  proto::ServiceConfig c;
  proto::TrainConfig* t = c.mutable_train();
  t->mutable_run()->set_run_dir(run_dir);
  t->mutable_run()->set_seed(1);
  t->mutable_run()->set_log_level("info");
  t->set_skill_model(skill_model);
  t->mutable_env()->set_layout("demo");
  t->mutable_env()->set_episode_length(400);
  t->mutable_agent()->set_batch_size(32);
  t->mutable_agent()->add_critic_hidden(32);
  t->mutable_agent()->add_critic_hidden(32);
  t->set_warmup_transitions(200);
  t->set_replay_capacity(100000);
  t->set_env_steps(100000000);  // tests stop the daemons themselves
  t->set_eval_episodes(1);
  c.mutable_replay()->set_checkpoint_every_s(1);
  c.mutable_learner()->set_publish_every(10);
  c.mutable_learner()->set_checkpoint_every(50);
  c.mutable_actor()->set_envs(4);
  c.mutable_actor()->set_batch_transitions(8);
  c.mutable_actor()->set_eval_every_updates(100);
  return c;
}

// Writes `config` to `path` (what every daemon loads).
inline void WriteConfig(const std::string& path, const proto::ServiceConfig& config) {
  ASSERT_TRUE(config::SaveTextConfig(path, config).ok());
}

// A daemon process and the endpoints it reported.
struct RunningDaemon {
  std::optional<process::ChildProcess> process;
  proto::Endpoints endpoints;
};

// Starts `spirl <args>`; when `endpoint_file` is set, waits for it (and fails the test if the
// daemon exits first).
inline RunningDaemon StartDaemon(std::vector<std::string> args, const std::string& log,
                                 const std::string& endpoint_file = "") {
  RunningDaemon d;
  std::vector<std::string> argv{SPIRL_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  if (!endpoint_file.empty()) {
    std::remove(endpoint_file.c_str());
    argv.push_back("--endpoint-file");
    argv.push_back(endpoint_file);
  }
  auto child = process::ChildProcess::Start(argv, log);
  EXPECT_TRUE(child.ok()) << child.status().ToString();
  if (!child.ok()) return d;
  d.process.emplace(std::move(child).value());
  if (endpoint_file.empty()) return d;
  const auto deadline = std::chrono::steady_clock::now() + milliseconds(60000);
  while (std::chrono::steady_clock::now() < deadline) {
    auto e = net::WaitForEndpointFile(endpoint_file, milliseconds(100));
    if (e.ok()) {
      d.endpoints = *e;
      return d;
    }
    if (auto exit = d.process->Poll()) {
      ADD_FAILURE() << args[0] << " exited (" << exit->ToString() << ") before listening; see "
                    << log;
      return d;
    }
  }
  ADD_FAILURE() << args[0] << " did not write " << endpoint_file;
  return d;
}

// Asks the replay for its Stats (no handshake needed).
class StatsClient {
 public:
  explicit StatsClient(const std::string& replay)
      : socket_(zmq::socket_type::dealer), endpoint_(replay) {
    EXPECT_TRUE(socket_.Connect(replay).ok());
  }
  std::optional<proto::Stats> Get(milliseconds timeout = milliseconds(3000)) {
    proto::Message request;
    request.mutable_stats_request();
    if (!socket_.Send(request).ok()) return std::nullopt;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      auto r = socket_.Receive(milliseconds(100));
      if (r && r->status.ok() && r->message.has_stats()) return r->message.stats();
    }
    // A lost reply (the replay restarted): reconnect so later requests are not stuck behind it.
    socket_ = net::Socket(zmq::socket_type::dealer);
    EXPECT_TRUE(socket_.Connect(endpoint_).ok());
    return std::nullopt;
  }

 private:
  net::Socket socket_;
  std::string endpoint_;
};

// Asks the learner for its current parameter snapshot (SnapshotRequest{have_version = 0}).
inline std::optional<proto::ParameterSnapshot> CurrentSnapshot(
    const std::string& snapshot_endpoint, milliseconds timeout = milliseconds(5000)) {
  net::Socket socket(zmq::socket_type::dealer);
  if (!socket.Connect(snapshot_endpoint).ok()) return std::nullopt;
  proto::Message request;
  request.mutable_snapshot_request()->set_have_version(0);
  if (!socket.Send(request, {}, /*dont_wait=*/false).ok()) return std::nullopt;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto r = socket.Receive(milliseconds(100));
    if (r && r->status.ok() && r->message.has_snapshot()) return r->message.snapshot();
  }
  return std::nullopt;
}

}  // namespace spirl::integration
