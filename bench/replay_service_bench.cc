// Replay server benchmarks over tcp loopback, maze sizes (obs_dim 30, action_dim 10), a
// rate limiter that never blocks, no checkpoints; server and client share this process:
//   BM_ReplayInsertTcp/B: transitions/s stored by one actor-like client sending batches of B
//     transitions with the protocol's credit window (8 unacked batches); items_per_second.
//     In memory: no insert log, acks once stored.
//   BM_ReplayInsertTcpDurable/B: the same with durable acks (the default): every batch in the
//     insert log, fsync'd before its ack (group commit), in a temporary directory on the
//     disk that holds /tmp; syncs_per_second and batches_per_sync say how the syncs were
//     shared.
//   BM_InsertLogAppendSync/B: the disk's own limit for that: one batch of B transitions
//     appended and fsync'd per iteration (no grouping); sync_ms is the mean fsync.
//   BM_ReplaySampleTcp/B/P: SampleBatch replies of B transitions per second to one
//     learner-like client keeping P requests in flight; p50_us / p99_us are request -> reply
//     latencies.

#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <vector>

#include "common/config/service_config.h"
#include "common/config/text_config.h"
#include "common/io/temp_dir.h"
#include "common/net/protocol.h"
#include "replay/server/insert_log.h"
#include "replay/server/replay_server.h"

namespace spirl::replay {
namespace {

constexpr uint32_t kObsDim = 30;
constexpr uint32_t kActionDim = 10;
constexpr uint32_t kCredits = 8;
constexpr auto kTimeout = std::chrono::milliseconds(10000);

proto::EnvSpec Spec() {
  proto::EnvSpec s;
  s.set_obs_dim(kObsDim);
  s.set_action_dim(kActionDim);
  s.set_horizon(10);
  return s;
}

proto::ServiceConfig BenchConfig() {
  auto c = config::ParseTextConfig<proto::ServiceConfig>(
      R"(train { skill_model: "unused" replay_capacity: 100000 }
         replay { samples_per_insert: 1 min_size_to_sample: 1 error_buffer: 1e15 credits: 8 })",
      "<bench>");
  SPIRL_CHECK(c.ok(), c.status().ToString());
  SPIRL_CHECK(config::ValidateServiceConfig(&*c).ok(), "bench config invalid");
  return *c;
}

proto::Message MakeBatch(uint32_t count) {
  proto::Message m;
  proto::InsertBatch* b = m.mutable_insert();
  b->set_client_id("actor-0");
  b->set_count(count);
  for (uint32_t i = 0; i < count * kObsDim; ++i) {
    b->add_obs(0.001f * static_cast<float>(i));
    b->add_next_obs(0.002f * static_cast<float>(i));
  }
  for (uint32_t i = 0; i < count * kActionDim; ++i)
    b->add_action(0.01f * static_cast<float>(i % 100));
  for (uint32_t i = 0; i < count; ++i) {
    b->add_reward(-1.0f);
    b->add_done(0.0f);
    b->add_env_steps(10);
    b->add_policy_version(1);
  }
  return m;
}

struct Bench {
  std::unique_ptr<io::TempDirectory> dir;  // durable: the checkpoint and the insert log
  std::unique_ptr<ReplayServer> server;
  std::unique_ptr<net::Socket> client;
};

// A server on tcp://127.0.0.1:* and a client that has said hello as `role`. `durable`: with
// checkpoints (one an hour) and the insert log, in a temporary run directory.
Bench Connect(proto::Role role, const char* id, bool durable = false) {
  spdlog::set_level(spdlog::level::warn);  // keep stdout for the JSON report
  Bench b;
  ReplayServerOptions options;
  options.bind = "tcp://127.0.0.1:*";
  options.checkpoints = durable;
  options.seed = 1;
  proto::ServiceConfig config = BenchConfig();
  if (durable) {
    auto dir = io::TempDirectory::Create("spirl_bench_replay_");
    SPIRL_CHECK(dir.ok(), dir.status().ToString());
    b.dir = std::make_unique<io::TempDirectory>(std::move(dir).value());
    options.run_dir = b.dir->path();
    config.mutable_replay()->set_checkpoint_every_s(3600);
    config.mutable_replay()->set_durable_acks(true);
  }
  auto server = ReplayServer::Create(config, options);
  SPIRL_CHECK(server.ok(), server.status().ToString());
  b.server = std::move(server).value();
  auto endpoint = b.server->Start();
  SPIRL_CHECK(endpoint.ok(), endpoint.status().ToString());
  b.client = std::make_unique<net::Socket>(zmq::socket_type::dealer);
  SPIRL_CHECK(b.client->Connect(*endpoint).ok(), "connect");
  SPIRL_CHECK(
      b.client->Send(net::MakeHello(role, id, Spec(), b.server->config_fingerprint()), {}, false)
          .ok(),
      "");
  auto reply = b.client->Receive(kTimeout);
  SPIRL_CHECK(reply && reply->message.hello_reply().accepted(), "hello refused");
  return b;
}

void ExpectAck(net::Socket& socket) {
  auto reply = socket.Receive(kTimeout);
  SPIRL_CHECK(reply && reply->status.ok() && reply->message.has_insert_ack(),
              reply ? reply->message.DebugString() : std::string("no ack"));
}

void InsertTcp(benchmark::State& state, bool durable) {
  const auto count = static_cast<uint32_t>(state.range(0));
  Bench b = Connect(proto::ACTOR, "actor-0", durable);
  const auto start = std::chrono::steady_clock::now();
  proto::Message batch = MakeBatch(count);
  std::string bytes;
  uint64_t sequence = 0;
  uint32_t in_flight = 0;
  for (auto _ : state) {
    if (in_flight == kCredits) {
      ExpectAck(*b.client);
      --in_flight;
    }
    batch.mutable_insert()->set_sequence(++sequence);
    batch.SerializeToString(&bytes);
    SPIRL_CHECK(b.client->SendBytes(bytes, {}, false).ok(), "send");
    ++in_flight;
  }
  while (in_flight > 0) {
    ExpectAck(*b.client);
    --in_flight;
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * count);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(bytes.size()));
  const proto::Stats stats = b.server->GetStats();
  state.counters["table_size"] = static_cast<double>(stats.size());
  if (durable) {
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.counters["syncs_per_second"] = static_cast<double>(stats.log_syncs()) / seconds;
    state.counters["batches_per_sync"] =
        static_cast<double>(state.iterations()) /
        std::max<double>(1.0, static_cast<double>(stats.log_syncs()));
    state.counters["sync_ms"] = stats.mean_log_sync_ms();
  }
  b.server.reset();  // its final checkpoint goes to the temporary directory
}

void BM_ReplayInsertTcp(benchmark::State& state) { InsertTcp(state, /*durable=*/false); }
BENCHMARK(BM_ReplayInsertTcp)->Arg(64)->Arg(256)->UseRealTime()->Unit(benchmark::kMicrosecond);

void BM_ReplayInsertTcpDurable(benchmark::State& state) { InsertTcp(state, /*durable=*/true); }
BENCHMARK(BM_ReplayInsertTcpDurable)
    ->Arg(64)
    ->Arg(256)
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

void BM_InsertLogAppendSync(benchmark::State& state) {
  const auto count = static_cast<int>(state.range(0));
  auto dir = io::TempDirectory::Create("spirl_bench_log_");
  SPIRL_CHECK(dir.ok(), dir.status().ToString());
  auto log = InsertLog::Open(dir->File("replay"), 1);
  SPIRL_CHECK(log.ok(), log.status().ToString());
  LoggedBatch batch;
  batch.client_id = "actor-0";
  const auto record = std::make_shared<const std::string>(28 + 4 * (2 * kObsDim + kActionDim), 'x');
  for (int i = 0; i < count; ++i) batch.transitions.push_back(record);
  for (auto _ : state) {
    ++batch.sequence;
    SPIRL_CHECK((*log)->Append(batch).ok(), "append");
    SPIRL_CHECK((*log)->Sync().ok(), "sync");
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * count);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * count *
                          static_cast<int64_t>(record->size()));
  state.counters["sync_ms"] = static_cast<double>((*log)->sync_micros()) / 1000.0 /
                              std::max<double>(1.0, static_cast<double>((*log)->syncs()));
}
BENCHMARK(BM_InsertLogAppendSync)->Arg(256)->UseRealTime()->Unit(benchmark::kMicrosecond);

void BM_ReplaySampleTcp(benchmark::State& state) {
  const auto batch_size = static_cast<uint32_t>(state.range(0));
  const auto prefetch = static_cast<uint32_t>(state.range(1));
  Bench actor = Connect(proto::ACTOR, "actor-0");
  {  // fill 20000 transitions
    proto::Message batch = MakeBatch(250);
    for (uint64_t s = 1; s <= 80; ++s) {
      batch.mutable_insert()->set_sequence(s);
      SPIRL_CHECK(actor.client->Send(batch, {}, false).ok(), "send");
      ExpectAck(*actor.client);
    }
  }
  net::Socket learner(zmq::socket_type::dealer);
  SPIRL_CHECK(learner.Connect(actor.server->endpoint()).ok(), "connect");
  SPIRL_CHECK(learner
                  .Send(net::MakeHello(proto::LEARNER, "learner", Spec(),
                                       actor.server->config_fingerprint()),
                        {}, false)
                  .ok(),
              "");
  SPIRL_CHECK(learner.Receive(kTimeout).has_value(), "hello");

  using Clock = std::chrono::steady_clock;
  std::deque<Clock::time_point> sent;
  std::vector<double> latencies_us;
  uint64_t request_id = 0;
  proto::Message request;
  request.mutable_sample_request()->set_batch_size(batch_size);
  request.mutable_sample_request()->set_policy_version(1);
  auto send = [&] {
    request.mutable_sample_request()->set_request_id(++request_id);
    sent.push_back(Clock::now());
    SPIRL_CHECK(learner.Send(request, {}, false).ok(), "send");
  };
  auto receive = [&] {
    auto reply = learner.Receive(kTimeout);
    SPIRL_CHECK(reply && reply->message.has_sample_batch() &&
                    reply->message.sample_batch().count() == batch_size,
                "bad sample reply");
    latencies_us.push_back(
        std::chrono::duration<double, std::micro>(Clock::now() - sent.front()).count());
    sent.pop_front();
  };
  for (uint32_t i = 0; i < prefetch; ++i) send();
  for (auto _ : state) {
    receive();
    send();
  }
  while (!sent.empty()) receive();
  std::sort(latencies_us.begin(), latencies_us.end());
  auto percentile = [&](double p) {
    return latencies_us[std::min(
        latencies_us.size() - 1,
        static_cast<size_t>(p * static_cast<double>(latencies_us.size())))];
  };
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * batch_size);
  state.counters["batches_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["p50_us"] = percentile(0.50);
  state.counters["p99_us"] = percentile(0.99);
}
BENCHMARK(BM_ReplaySampleTcp)
    ->Args({256, 1})
    ->Args({256, 4})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace spirl::replay
