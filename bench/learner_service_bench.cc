// The learner daemon's transport cost at the maze sizes (demo maze observations, the default
// maze skill model: policy/prior 8-layer MLPs of width 128 with BatchNorm, critics 2 x 256,
// batch 256):
//   BM_LearnerAgentUpdate: SacAgent::Update alone on one fixed batch (the ceiling).
//   BM_LearnerDaemonUpdates/0|1: LearnerDaemon::Run for 300 updates against an in-process
//     fake replay that answers every SampleRequest at once with a pre-built batch, over
//     inproc:// (0) or tcp://127.0.0.1 (1); includes decoding, validation, publishing every
//     50 updates and the metrics. With prefetch the round trip overlaps the update, so the
//     two rates should match.

#include <benchmark/benchmark.h>

#include <atomic>
#include <filesystem>
#include <thread>

#include "common/config/config_errors.h"
#include "common/config/train_config.h"
#include "common/io/temp_dir.h"
#include "common/logging/logging.h"
#include "common/model/skill_model_config.h"
#include "common/model/skill_model_io.h"
#include "common/net/socket.h"
#include "env_spec/maze_env_config.h"
#include "envs/env_factory.h"
#include "learner/sac/agent_factory.h"
#include "learner/service/learner_daemon.h"

namespace spirl::learner {
namespace {

constexpr int kBatch = 256;
constexpr int kUpdatesPerRun = 300;

// A skill model directory with the default maze model, random weights.
struct BenchSetup {
  io::TempDirectory dir = std::move(io::TempDirectory::Create("spirl_learner_bench_")).value();
  proto::ServiceConfig config;
  BenchSetup() {
    proto::TrainConfig& t = *config.mutable_train();
    t.mutable_env()->set_layout("demo");
    auto env = envs::MakeMazeEnv(t.env());
    proto::SkillModelSpec spec;
    config::ConfigErrors errors;
    model::ResolveSkillModelConfig(spec.mutable_model(), "maze", errors);
    int prior_dim = 0;
    for (const std::string& p : spec.model().prior_obs_parts())
      prior_dim += (*env)->observation_spec().Find(p)->size;
    spec.set_domain("maze");
    spec.set_action_dim(2);
    spec.set_prior_input_dim(static_cast<uint32_t>(prior_dim));
    nn::Rng rng(1);
    model::SkillModel skill(spec.model(), model::DimsOf(spec), &rng);
    std::filesystem::create_directories(dir.File("skills"));
    (void)model::SaveSkillModel(dir.File("skills"), spec, &skill);
    t.set_skill_model(dir.File("skills"));
    t.mutable_agent()->set_batch_size(kBatch);
    t.mutable_run()->set_log_level("warn");
    t.set_warmup_transitions(10);
    // Batch i reports (i + 1) * 10 env steps: kUpdatesPerRun updates reach this budget.
    t.set_env_steps(10 * (kUpdatesPerRun - 1));
  }
};

// Answers Hello and every SampleRequest at once with one pre-serialised batch.
class InstantReplay {
 public:
  explicit InstantReplay(const std::string& bind) : socket_(zmq::socket_type::router) {
    endpoint_ = socket_.Bind(bind).value();
    thread_ = std::thread([this] { Serve(); });
  }
  ~InstantReplay() {
    stop_.store(true);
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }

 private:
  void Serve() {
    proto::Message batch;
    uint64_t i = 0;
    while (!stop_.load()) {
      auto r = socket_.Receive(std::chrono::milliseconds(5));
      if (!r || !r->status.ok()) continue;
      proto::Message reply;
      if (r->message.has_hello()) {
        env_ = r->message.hello().env();
        reply.mutable_hello_reply()->set_accepted(true);
        reply.mutable_hello_reply()->set_server_instance("bench");
        (void)socket_.Send(reply, r->identity, /*dont_wait=*/false);
        nn::Rng rng(7);
        proto::SampleBatch* b = batch.mutable_sample_batch();
        b->set_count(kBatch);
        for (uint32_t k = 0; k < kBatch * env_.obs_dim(); ++k)
          b->add_obs(static_cast<float>(rng.Normal()));
        for (uint32_t k = 0; k < kBatch * env_.action_dim(); ++k)
          b->add_action(rng.Uniform(-1.5f, 1.5f));
        for (uint32_t k = 0; k < kBatch; ++k) b->add_reward(rng.Uniform(0, 1));
        for (uint32_t k = 0; k < kBatch * env_.obs_dim(); ++k)
          b->add_next_obs(static_cast<float>(rng.Normal()));
        for (uint32_t k = 0; k < kBatch; ++k) b->add_done(k % 16 == 0 ? 1.0f : 0.0f);
        for (uint32_t k = 0; k < kBatch; ++k) b->add_policy_version(1);
      } else if (r->message.has_sample_request()) {
        batch.mutable_sample_batch()->set_request_id(r->message.sample_request().request_id());
        batch.mutable_sample_batch()->set_inserted_env_steps(++i * 10);
        (void)socket_.Send(batch, r->identity, /*dont_wait=*/false);
      }
    }
  }

  net::Socket socket_;
  std::string endpoint_;
  proto::EnvSpec env_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
};

void BM_LearnerAgentUpdate(benchmark::State& state) {
  (void)logging::InitLogging("warn", "bench");
  BenchSetup setup;
  proto::ServiceConfig c = setup.config;
  (void)config::ValidateTrainConfig(c.mutable_train());
  auto models = LoadPretrainedModels(c.train());
  auto env = envs::MakeMazeEnv(c.train().env());
  if (!models.ok() || !env.ok()) {
    state.SkipWithError("setup failed");
    return;
  }
  auto agent =
      CreateSacAgent(c.train(), *models, (*env)->observation_spec(), (*env)->action_spec().dim);
  if (!agent.ok()) {
    state.SkipWithError(agent.status().ToString().c_str());
    return;
  }
  const int obs_dim = (*env)->observation_spec().dim;
  nn::Rng rng(1);
  replay::TransitionBatch b{rng.NormalMatrix(obs_dim, kBatch),
                            rng.UniformMatrix((*agent)->action_dim(), kBatch, -1.5, 1.5),
                            rng.UniformMatrix(1, kBatch, 0, 1), rng.NormalMatrix(obs_dim, kBatch),
                            nn::Matrix::Zero(1, kBatch)};
  for (auto _ : state) benchmark::DoNotOptimize((*agent)->Update(b, &rng).critic_loss);
  state.counters["updates_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LearnerAgentUpdate)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_LearnerDaemonUpdates(benchmark::State& state) {
  (void)logging::InitLogging("warn", "bench");
  const bool tcp = state.range(0) == 1;
  static std::atomic<int> run{0};
  BenchSetup setup;
  double seconds = 0, waiting = 0;
  int64_t updates = 0;
  for (auto _ : state) {
    const int n = run.fetch_add(1);
    InstantReplay replay(tcp ? "tcp://127.0.0.1:*"
                             : "inproc://learner-bench-replay-" + std::to_string(n));
    proto::ServiceConfig c = setup.config;
    c.mutable_train()->mutable_run()->set_run_dir(setup.dir.File("run" + std::to_string(n)));
    c.mutable_learner()->set_replay(replay.endpoint());
    c.mutable_learner()->set_params_bind(
        tcp ? "tcp://127.0.0.1:*" : "inproc://learner-bench-params-" + std::to_string(n));
    c.mutable_learner()->set_snapshot_bind(
        tcp ? "tcp://127.0.0.1:*" : "inproc://learner-bench-snap-" + std::to_string(n));
    auto daemon = LearnerDaemon::Create(c);
    if (!daemon.ok()) {
      state.SkipWithError(daemon.status().ToString().c_str());
      return;
    }
    const auto start = std::chrono::steady_clock::now();
    auto result = (*daemon)->Run();
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!result.ok()) {
      state.SkipWithError(result.status().ToString().c_str());
      return;
    }
    state.SetIterationTime(s);
    seconds += s;
    updates += result->updates;
    waiting += result->replay_wait_s;
  }
  state.counters["updates_per_s"] = static_cast<double>(updates) / std::max(1e-9, seconds);
  state.counters["replay_wait_ms_per_update"] =
      1e3 * waiting / static_cast<double>(std::max<int64_t>(1, updates));
  state.counters["updates_per_run"] =
      static_cast<double>(updates) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_LearnerDaemonUpdates)
    ->Arg(0)
    ->Arg(1)
    ->UseManualTime()
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace spirl::learner
