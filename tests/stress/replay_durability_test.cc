// Real `spirl replay` processes against clients in this test: SIGKILLed at random moments
// while a client inserts, the replay loses no acknowledged transition (the client keeps only
// its unacknowledged batches); and under a flood of large inserts, oversized frames and a
// reader that never reads, its RSS stays within its byte budget plus a fixed overhead while
// another client's stats round trips stay fast.

#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <deque>
#include <fstream>
#include <map>
#include <random>

#include "tests/integration/service_cluster.h"

namespace spirl::integration {
namespace {

constexpr uint32_t kObs = 6, kAction = 3;

proto::EnvSpec Spec() {
  proto::EnvSpec s;
  s.set_obs_dim(kObs);
  s.set_action_dim(kAction);
  s.set_horizon(10);
  return s;
}

// A replay-only config: no models are loaded (--env-spec pins the spec).
proto::ServiceConfig ReplayConfig(const std::string& run_dir) {
  auto c = config::ParseTextConfig<proto::ServiceConfig>(
      R"(train { skill_model: "unused" replay_capacity: 1000000 run { log_level: "info" } }
         replay { samples_per_insert: 0.001 error_buffer: 1000000 min_size_to_sample: 1 checkpoint_every_s: 1 })",
      "<test>");
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  c->mutable_train()->mutable_run()->set_run_dir(run_dir);
  return *c;
}

proto::Message Batch(uint64_t sequence, uint32_t count) {
  proto::Message m;
  proto::InsertBatch* b = m.mutable_insert();
  b->set_sequence(sequence);
  b->set_count(count);
  for (uint32_t i = 0; i < count; ++i) {
    for (uint32_t j = 0; j < kObs; ++j) {
      b->add_obs(static_cast<float>(sequence));
      b->add_next_obs(static_cast<float>(i));
    }
    for (uint32_t j = 0; j < kAction; ++j) b->add_action(0.5f);
    b->add_reward(1.0f);
    b->add_done(0.0f);
    b->add_env_steps(10);
    b->add_policy_version(1);
  }
  return m;
}

std::string Fingerprint(const proto::ServiceConfig& config) {
  proto::ServiceConfig c = config;
  EXPECT_TRUE(config::ValidateServiceConfig(&c).ok());
  return config::ConfigFingerprint(c);
}

// Resident memory of a process in MiB (VmRSS), or -1.
double RssMiB(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return -1;
}

class ReplayDurabilityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto dir = io::TempDirectory::Create("spirl_replay_durability_");
    ASSERT_TRUE(dir.ok());
    dir_ = std::make_unique<io::TempDirectory>(std::move(dir).value());
  }
  RunningDaemon StartReplay(const std::string& config, int start) {
    return StartDaemon({"replay", config, "--bind", "tcp://127.0.0.1:*", "--env-spec", "6,3,10"},
                       dir_->File("replay-" + std::to_string(start) + ".log"),
                       dir_->File("replay.endpoints"));
  }
  std::unique_ptr<io::TempDirectory> dir_;
};

TEST_F(ReplayDurabilityTest, NoAcknowledgedTransitionIsLostOverRepeatedSigkills) {
  const proto::ServiceConfig c = ReplayConfig(dir_->File("run"));
  const std::string config = dir_->File("replay.pbtxt");
  WriteConfig(config, c);
  const std::string fingerprint = Fingerprint(c);
  constexpr uint32_t kPerBatch = 16;
  constexpr size_t kWindow = 8;  // the credit window
  constexpr int kKills = 6;
  std::mt19937 rng(20261218);
  std::uniform_int_distribution<int> acks_before_kill(1, 400);

  uint64_t next_sequence = 1, acked = 0;  // acked: highest acknowledged sequence
  std::deque<uint64_t> unacked;           // the only batches this client keeps
  uint64_t lost = 0, checked_restarts = 0;
  for (int start = 0; start <= kKills; ++start) {
    RunningDaemon replay = StartReplay(config, start);
    ASSERT_TRUE(replay.process.has_value());
    net::Socket socket(zmq::socket_type::dealer);
    ASSERT_TRUE(socket.Connect(replay.endpoints.replay()).ok());
    ASSERT_TRUE(
        socket.Send(net::MakeHello(proto::ACTOR, "actor-0", Spec(), fingerprint), {}, false).ok());
    std::optional<net::Received> hello = socket.Receive(milliseconds(10000));
    ASSERT_TRUE(hello && hello->message.has_hello_reply())
        << "no hello reply after start " << start;
    ASSERT_TRUE(hello->message.hello_reply().accepted()) << hello->message.hello_reply().reason();
    const uint64_t stored = hello->message.hello_reply().last_sequence();
    // Everything acknowledged before the kill must have survived it.
    if (stored < acked) lost += acked - stored;
    EXPECT_GE(stored, acked) << "start " << start << ": the replay lost acknowledged batches "
                             << stored + 1 << ".." << acked;
    if (start > 0) {
      auto stats = StatsClient(replay.endpoints.replay()).Get();
      ASSERT_TRUE(stats.has_value());
      EXPECT_EQ(stats->inserted_transitions(), stored * kPerBatch) << "start " << start;
      EXPECT_EQ(stats->size(), stored * kPerBatch) << "start " << start;
      ++checked_restarts;
    }
    acked = std::max(acked, stored);
    while (!unacked.empty() && unacked.front() <= stored) unacked.pop_front();
    // Resend what was sent but not stored, then go on; after the last start, insert a while
    // and stop cleanly.
    std::deque<uint64_t> to_send(unacked.begin(), unacked.end());
    unacked.clear();
    const int kill_after = start < kKills ? acks_before_kill(rng) : 200;
    int acks = 0;
    while (acks < kill_after) {
      while (unacked.size() < kWindow) {
        uint64_t s;
        if (!to_send.empty()) {
          s = to_send.front();
          to_send.pop_front();
        } else {
          s = next_sequence++;
        }
        ASSERT_TRUE(socket.Send(Batch(s, kPerBatch), {}, false).ok());
        unacked.push_back(s);
      }
      std::optional<net::Received> r = socket.Receive(milliseconds(10000));
      ASSERT_TRUE(r && r->status.ok()) << "no reply from the replay (start " << start << ")";
      ASSERT_TRUE(r->message.has_insert_ack()) << r->message.DebugString();
      const uint64_t s = r->message.insert_ack().sequence();
      acked = std::max(acked, s);
      while (!unacked.empty() && unacked.front() <= s) unacked.pop_front();
      ++acks;
    }
    if (start < kKills) {
      replay.process->Signal(SIGKILL);  // right after an ack: the most acks at risk
      ASSERT_TRUE(replay.process->Wait(milliseconds(10000)).has_value());
    } else {
      replay.process->Signal(SIGTERM);
      auto exit = replay.process->Wait(milliseconds(30000));
      ASSERT_TRUE(exit.has_value());
      EXPECT_EQ(exit->ToString(), "exit code 0");
    }
  }
  EXPECT_EQ(lost, 0u);
  EXPECT_EQ(checked_restarts, static_cast<uint64_t>(kKills));
  std::printf("replay SIGKILLed %d times; %llu batches acknowledged, %llu lost\n", kKills,
              static_cast<unsigned long long>(acked), static_cast<unsigned long long>(lost));
}

// One hostile run against a replay: a flood of 4 MiB inserts (2 a round) sent without waiting (and
// never reading a reply), oversized frames, and a reader that asks for stats and never
// reads, while a prober times stats round trips and the replay's RSS is sampled.
struct FloodResult {
  double baseline_mib = 0, max_mib = 0, p95_ms = 0, max_ms = 0;
  proto::Stats stats;
  int probes = 0;           // stats round trips during the flood
  int answered_queued = 0;  // of them, answered while inserts sat in the queue
};

FloodResult Flood(const std::string& endpoint, pid_t pid, const std::string& fingerprint,
                  int rounds, net::Socket* flooder_out) {
  FloodResult result;
  auto hello = [&](net::Socket& s, proto::Role role, const std::string& id) {
    EXPECT_TRUE(s.Send(net::MakeHello(role, id, Spec(), fingerprint), {}, false).ok());
    std::optional<net::Received> r = s.Receive(milliseconds(10000));
    EXPECT_TRUE(r && r->message.has_hello_reply() && r->message.hello_reply().accepted());
  };
  // Its own ZeroMQ context (I/O thread), as another client process would have: the flood's
  // sends must not queue ahead of the probe on this side.
  zmq::context_t probe_context(1);
  net::Socket prober(zmq::socket_type::dealer, {}, &probe_context);
  EXPECT_TRUE(prober.Connect(endpoint).ok());
  proto::Message stats_request;
  stats_request.mutable_stats_request();
  auto round_trip_ms = [&]() -> double {
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_TRUE(prober.Send(stats_request, {}, false).ok());
    std::optional<net::Received> r = prober.Receive(milliseconds(10000));
    EXPECT_TRUE(r && r->message.has_stats());
    if (r && r->message.has_stats()) result.stats = r->message.stats();
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  for (int i = 0; i < 5; ++i) round_trip_ms();
  result.baseline_mib = result.max_mib = RssMiB(pid);

  net::SocketOptions big;
  big.send_hwm = 100000;
  net::Socket& flooder = *flooder_out;
  flooder = net::Socket(zmq::socket_type::dealer, big);
  EXPECT_TRUE(flooder.Connect(endpoint).ok());
  hello(flooder, proto::ACTOR, "flooder");
  std::string payload;
  EXPECT_TRUE(
      Batch(1, (4u << 20) / (4 * (2 * kObs + kAction + 2) + 12)).SerializeToString(&payload));
  // Oversized frames (beyond max_message_bytes): ZeroMQ drops that connection.
  net::Socket oversized(zmq::socket_type::dealer, big);
  EXPECT_TRUE(oversized.Connect(endpoint).ok());
  const std::string huge(20 << 20, 'x');
  // The slow reader.
  net::Socket slow(zmq::socket_type::dealer, big);
  EXPECT_TRUE(slow.Connect(endpoint).ok());
  std::vector<double> rtts;
  for (int round = 0; round < rounds; ++round) {
    for (int i = 0; i < 2; ++i) EXPECT_TRUE(flooder.SendBytes(payload, {}, false).ok());
    if (round % 10 == 0) (void)oversized.SendBytes(huge, {}, /*dont_wait=*/true);
    for (int i = 0; i < 200; ++i) (void)slow.Send(stats_request, {}, /*dont_wait=*/true);
    rtts.push_back(round_trip_ms());
    ++result.probes;
    if (result.stats.queued_bytes() > 0) ++result.answered_queued;
    result.max_mib = std::max(result.max_mib, RssMiB(pid));
  }
  std::sort(rtts.begin(), rtts.end());
  result.p95_ms = rtts[rtts.size() * 95 / 100];
  result.max_ms = rtts.back();
  round_trip_ms();
  return result;
}

uint64_t Rejected(const proto::Stats& s, const std::string& reason) {
  return s.rejected().count(reason) ? s.rejected().at(reason) : 0;
}

TEST_F(ReplayDurabilityTest, FloodsOversizedFramesAndASlowReaderKeepRssInBudgetAndOthersServed) {
  constexpr int64_t kBudgetMiB = 64;
  proto::ServiceConfig c = ReplayConfig(dir_->File("run"));
  c.mutable_replay()->set_max_queued_bytes(kBudgetMiB << 20);
  c.mutable_replay()->set_max_message_bytes(16 << 20);
  c.mutable_replay()->set_credits(1024);  // the byte budget, not the window, must hold the flood
  c.mutable_replay()->set_checkpoint_every_s(3600);
  c.mutable_train()->set_replay_capacity(20000);
  // 1. The rate limiter holds every insert (no learner samples): the queue fills to the
  // budget and the rest is refused.
  c.mutable_replay()->set_samples_per_insert(1);
  c.mutable_replay()->set_error_buffer(2);
  c.mutable_replay()->set_min_size_to_sample(10);
  std::string config = dir_->File("held.pbtxt");
  WriteConfig(config, c);
  {
    RunningDaemon replay = StartReplay(config, 0);
    ASSERT_TRUE(replay.process.has_value());
    net::Socket flooder(zmq::socket_type::dealer);
    const FloodResult r =
        Flood(replay.endpoints.replay(), replay.process->pid(), Fingerprint(c), 30, &flooder);
    std::printf(
        "held flood: RSS %.0f -> max %.0f MiB (budget %lld MiB), peak queued %.1f MiB, %llu "
        "inserts refused "
        "over_budget; stats round trip p95 %.1f ms, max %.1f ms; %d of %d answered with "
        "inserts queued\n",
        r.baseline_mib, r.max_mib, static_cast<long long>(kBudgetMiB),
        r.stats.peak_queued_bytes() / 1048576.0,
        static_cast<unsigned long long>(Rejected(r.stats, "over_budget")), r.p95_ms, r.max_ms,
        r.answered_queued, r.probes);
    // 60 inserts of 4 MiB were sent and at most 12 fit the inserts' 48 MiB: once the replay
    // has read them all, at least 45 were refused.
    StatsClient stats(replay.endpoints.replay());
    uint64_t refused = 0;
    EXPECT_TRUE(WaitUntil(
        [&] {
          auto s = stats.Get();
          refused = s ? Rejected(*s, "over_budget") : refused;
          return refused >= 45;
        },
        milliseconds(30000)))
        << refused << " refused over_budget";
    EXPECT_LE(r.stats.peak_queued_bytes(), r.stats.max_queued_bytes());
    EXPECT_GT(r.stats.peak_queued_bytes(), r.stats.max_queued_bytes() / 2);
    // Fixed overhead: ZeroMQ's buffers, one message in parse, the process itself.
    EXPECT_LT(r.max_mib, r.baseline_mib + kBudgetMiB + 96)
        << "RSS grew beyond the budget plus overhead";
    // Other clients are served ahead of the queued flood, not behind it: the probe's stats
    // come back while the held inserts are still queued (a property, not a timing; the
    // round trips' p95 above is for the log).
    EXPECT_GE(r.answered_queued, r.probes - 2)
        << "stats were answered only once the queue had drained";
    replay.process->Signal(SIGKILL);
    ASSERT_TRUE(replay.process->Wait(milliseconds(10000)).has_value());
  }
  // 2. Inserts flow (no rate limit): the worker stores the flood as fast as it can, and the
  // memory comes back once it ends.
  c = ReplayConfig(dir_->File("run2"));
  c.mutable_replay()->set_max_queued_bytes(kBudgetMiB << 20);
  c.mutable_replay()->set_max_message_bytes(16 << 20);
  c.mutable_replay()->set_credits(1024);
  c.mutable_replay()->set_checkpoint_every_s(3600);
  c.mutable_train()->set_replay_capacity(20000);
  config = dir_->File("free.pbtxt");
  WriteConfig(config, c);
  RunningDaemon replay = StartReplay(config, 1);
  ASSERT_TRUE(replay.process.has_value());
  const pid_t pid = replay.process->pid();
  net::Socket flooder(zmq::socket_type::dealer);
  const FloodResult r = Flood(replay.endpoints.replay(), pid, Fingerprint(c), 30, &flooder);
  std::printf(
      "flowing flood: RSS %.0f -> max %.0f MiB, peak queued %.1f MiB; stats round trip p95 %.1f "
      "ms, max "
      "%.1f ms\n",
      r.baseline_mib, r.max_mib, r.stats.peak_queued_bytes() / 1048576.0, r.p95_ms, r.max_ms);
  EXPECT_LE(r.stats.peak_queued_bytes(), r.stats.max_queued_bytes());
  EXPECT_LT(r.max_mib, r.baseline_mib + kBudgetMiB + 96);
  flooder = net::Socket(zmq::socket_type::dealer);  // the flood ends
  StatsClient stats(replay.endpoints.replay());
  double after = RssMiB(pid);
  // The table's 20k items (~100 bytes each) stay; the flood's buffers go back.
  const bool returned = WaitUntil(
      [&] {
        auto s = stats.Get();
        after = RssMiB(pid);
        return s && s->queued_bytes() == 0 && after < r.baseline_mib + 32;
      },
      milliseconds(30000));
  std::printf("RSS %.0f MiB once the flood ended\n", after);
  EXPECT_TRUE(returned) << "memory not returned after the burst: " << after << " MiB";
  // The replay is still whole: a well-behaved actor is served.
  net::Socket actor(zmq::socket_type::dealer);
  ASSERT_TRUE(actor.Connect(replay.endpoints.replay()).ok());
  ASSERT_TRUE(
      actor.Send(net::MakeHello(proto::ACTOR, "actor-0", Spec(), Fingerprint(c)), {}, false).ok());
  std::optional<net::Received> h = actor.Receive(milliseconds(10000));
  ASSERT_TRUE(h && h->message.has_hello_reply() && h->message.hello_reply().accepted());
  ASSERT_TRUE(actor.Send(Batch(1, 4), {}, false).ok());
  std::optional<net::Received> ack = actor.Receive(milliseconds(30000));
  ASSERT_TRUE(ack && ack->message.has_insert_ack())
      << (ack ? ack->message.DebugString() : "no reply");
  replay.process->Signal(SIGTERM);
  ASSERT_TRUE(replay.process->Wait(milliseconds(30000)).has_value());
}

}  // namespace
}  // namespace spirl::integration
