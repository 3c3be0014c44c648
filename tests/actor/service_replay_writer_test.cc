// ReplayWriter against a small fake replay ROUTER (real sockets over tcp loopback, a server
// thread that follows docs/protocol.md's insert rules and can refuse, withhold acks, go
// silent or "restart" with a lower last_sequence).

#include "actor/service/replay_writer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "common/net/protocol.h"

namespace spirl::actor {
namespace {

using std::chrono::milliseconds;
constexpr milliseconds kDeadline{5000};

// A replay that stores sequences per client and answers like the real one.
class FakeReplay {
 public:
  FakeReplay() : socket_(zmq::socket_type::router) {
    endpoint_ = socket_.Bind("tcp://127.0.0.1:*").value();
    thread_ = std::thread([this] { Serve(); });
  }
  ~FakeReplay() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }

  void Refuse(std::string reason) { Locked([&] { refuse_ = std::move(reason); }); }
  void SetCredits(uint32_t credits) { Locked([&] { credits_ = credits; }); }
  void SetLastSequence(uint64_t last) { Locked([&] { last_ = last; }); }
  // While withheld, inserts are stored but not acknowledged; releasing acknowledges what
  // was stored (one cumulative ack, sent by the server thread).
  void WithholdAcks(bool withhold) {
    Locked([&] {
      release_ = withhold_ && !withhold;
      withhold_ = withhold;
    });
  }
  void SetSilent(bool silent) { Locked([&] { silent_ = silent; }); }
  // A restart from an older checkpoint: new instance, clients must say hello again, and
  // only sequences <= last survive.
  void Restart(uint64_t last) {
    Locked([&] {
      instance_ = "instance-" + std::to_string(++restarts_);
      hello_done_.clear();
      last_ = std::min(last_, last);
      while (!stored_.empty() && stored_.back().first > last_) stored_.pop_back();
    });
  }

  // Waits until `pred` holds (checked under the lock after every message).
  bool WaitUntil(const std::function<bool()>& pred, milliseconds timeout = kDeadline) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, timeout, pred);
  }
  // Accessors for WaitUntil predicates (they run under the lock) and after waiting.
  uint64_t last_locked() const { return last_; }
  uint64_t max_outstanding_locked() const { return max_outstanding_; }
  int hellos_locked() const { return hellos_; }
  uint64_t duplicates_locked() const { return duplicates_; }
  std::vector<std::pair<uint64_t, float>> stored() {
    std::lock_guard<std::mutex> lock(mu_);
    return stored_;
  }
  uint64_t max_outstanding() {
    std::lock_guard<std::mutex> lock(mu_);
    return max_outstanding_;
  }
  uint64_t duplicates() {
    std::lock_guard<std::mutex> lock(mu_);
    return duplicates_;
  }
  proto::Hello last_hello() {
    std::lock_guard<std::mutex> lock(mu_);
    return last_hello_;
  }

 private:
  template <typename F>
  void Locked(F f) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      f();
    }
    cv_.notify_all();
  }

  void Serve() {
    while (!stop_) {
      std::optional<proto::Message> release;
      std::string to;
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (release_ && !peer_.empty()) {
          release.emplace().mutable_insert_ack()->set_sequence(last_);
          release->mutable_insert_ack()->set_credits(credits_);
          acked_ = last_;
          to = peer_;
        }
        release_ = false;
      }
      if (release) (void)socket_.Send(*release, to);
      std::optional<net::Received> r = socket_.Receive(milliseconds(5));
      if (!r) continue;
      std::optional<proto::Message> reply;
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (silent_) continue;
        peer_ = r->identity;
        const proto::Message& m = r->message;
        if (m.has_hello()) {
          ++hellos_;
          last_hello_ = m.hello();
          proto::HelloReply* h = reply.emplace().mutable_hello_reply();
          h->set_protocol_version(net::kProtocolVersion);
          h->set_server_instance(instance_);
          if (!refuse_.empty()) {
            h->set_accepted(false);
            h->set_reason(refuse_);
          } else {
            h->set_accepted(true);
            h->set_last_sequence(last_);
            h->set_credits(credits_);
            hello_done_.insert(r->identity);
            acked_ = last_;
          }
        } else if (m.has_insert()) {
          const proto::InsertBatch& b = m.insert();
          if (!hello_done_.count(r->identity)) {
            reply = net::MakeError("hello first");
          } else if (b.sequence() <= last_) {
            ++duplicates_;
            reply.emplace().mutable_insert_ack()->set_sequence(last_);
            reply->mutable_insert_ack()->set_duplicate(true);
            reply->mutable_insert_ack()->set_credits(credits_);
          } else if (b.sequence() > last_ + 1) {
            reply = net::MakeError("expected sequence " + std::to_string(last_ + 1));
          } else {
            last_ = b.sequence();
            stored_.push_back({b.sequence(), b.reward(0)});
            max_outstanding_ = std::max(max_outstanding_, last_ - acked_);
            if (!withhold_) {
              reply.emplace().mutable_insert_ack()->set_sequence(last_);
              reply->mutable_insert_ack()->set_credits(credits_);
              acked_ = last_;
            }
          }
        }
      }
      cv_.notify_all();
      if (reply) (void)socket_.Send(*reply, r->identity);
    }
  }

  net::Socket socket_;  // used by the server thread only
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::mutex mu_;
  std::condition_variable cv_;
  std::string refuse_, peer_, instance_ = "instance-0";
  uint32_t credits_ = 4;
  uint64_t last_ = 0, acked_ = 0, max_outstanding_ = 0, duplicates_ = 0;
  int hellos_ = 0, restarts_ = 0;
  bool withhold_ = false, release_ = false, silent_ = false;
  std::set<std::string> hello_done_;
  std::vector<std::pair<uint64_t, float>> stored_;  // (sequence, marker = reward[0])
  proto::Hello last_hello_;
  std::thread thread_;
};

ReplayWriterOptions Options(const FakeReplay& replay) {
  ReplayWriterOptions o;
  o.endpoint = replay.endpoint();
  o.client_id = "actor-3";
  o.env.set_obs_dim(2);
  o.env.set_action_dim(1);
  o.env.set_horizon(10);
  o.config_fingerprint = "00000000deadbeef";
  o.max_pending_batches = 16;
  o.resend_window = 4;
  o.nominal_batch_transitions = 1;
  o.reply_timeout = milliseconds(200);
  o.max_reply_timeout = milliseconds(400);
  return o;
}

// A one-transition batch whose reward carries `marker`, so stored data can be traced.
proto::InsertBatch Batch(float marker) {
  proto::InsertBatch b;
  b.set_count(1);
  for (float v : {0.0f, 1.0f}) b.add_obs(v);
  b.add_action(0.5f);
  b.add_reward(marker);
  for (float v : {1.0f, 2.0f}) b.add_next_obs(v);
  b.add_done(0.0f);
  b.add_env_steps(10);
  b.add_policy_version(1);
  return b;
}

// Pumps the writer until `pred` holds or the deadline passes.
bool PumpUntil(ReplayWriter& w, const std::function<bool()>& pred, milliseconds timeout = kDeadline) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    Status s = w.Pump(milliseconds(10));
    if (!s.ok()) return false;
  }
  return true;
}

TEST(ReplayWriterTest, HandshakeSendsRoleIdSpecAndFingerprintAndContinuesTheServersSequence) {
  FakeReplay replay;
  replay.SetLastSequence(41);  // this actor stored 41 batches before it restarted
  auto writer = ReplayWriter::Create(Options(replay)).value();
  ASSERT_TRUE(writer->Connect(kDeadline).ok());
  const proto::Hello hello = replay.last_hello();
  EXPECT_EQ(hello.role(), proto::ACTOR);
  EXPECT_EQ(hello.client_id(), "actor-3");
  EXPECT_EQ(hello.env().obs_dim(), 2u);
  EXPECT_EQ(hello.env().horizon(), 10u);
  EXPECT_EQ(hello.config_fingerprint(), "00000000deadbeef");
  EXPECT_EQ(hello.protocol_version(), net::kProtocolVersion);
  EXPECT_EQ(writer->next_sequence(), 42u);
  ASSERT_TRUE(writer->Enqueue(Batch(0)).ok());
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->pending() == 0; }));
  ASSERT_EQ(replay.stored().size(), 1u);
  EXPECT_EQ(replay.stored()[0].first, 42u);
}

TEST(ReplayWriterTest, RefusalIsAnErrorWithTheServersReason) {
  FakeReplay replay;
  replay.Refuse("config fingerprint differs (another task or method)");
  auto writer = ReplayWriter::Create(Options(replay)).value();
  Status s = writer->Connect(kDeadline);
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("config fingerprint differs"), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("actor-3"), std::string::npos);
  // Sticky: the daemon exits with it.
  EXPECT_EQ(writer->Pump(milliseconds(0)).code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(writer->Enqueue(Batch(0)).code(), StatusCode::kFailedPrecondition);
}

TEST(ReplayWriterTest, EnqueueBeforeTheHandshakeIsRefused) {
  FakeReplay replay;
  auto writer = ReplayWriter::Create(Options(replay)).value();
  EXPECT_EQ(writer->Enqueue(Batch(0)).code(), StatusCode::kFailedPrecondition);
}

TEST(ReplayWriterTest, NeverHasMoreThanCreditsBatchesUnacknowledged) {
  FakeReplay replay;
  replay.SetCredits(3);
  replay.WithholdAcks(true);
  auto writer = ReplayWriter::Create(Options(replay)).value();
  ASSERT_TRUE(writer->Connect(kDeadline).ok());
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(writer->Enqueue(Batch(static_cast<float>(i))).ok());
  ASSERT_TRUE(replay.WaitUntil([&] { return replay.last_locked() == 3; }));
  // More pumping sends nothing more while the acks are withheld.
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(writer->Pump(milliseconds(5)).ok());
  EXPECT_EQ(writer->in_flight(), 3u);
  EXPECT_EQ(replay.stored().size(), 3u);
  replay.WithholdAcks(false);  // acks everything stored so far; the rest flows with acks
  ASSERT_TRUE(writer->Flush(kDeadline).ok());
  EXPECT_EQ(replay.stored().size(), 10u);
  EXPECT_LE(replay.max_outstanding(), 3u);
}

TEST(ReplayWriterTest, CumulativeAcksFreePendingBatchesIntoTheResendWindow) {
  FakeReplay replay;
  replay.SetCredits(8);
  replay.WithholdAcks(true);
  auto writer = ReplayWriter::Create(Options(replay)).value();
  ASSERT_TRUE(writer->Connect(kDeadline).ok());
  for (int i = 0; i < 6; ++i) ASSERT_TRUE(writer->Enqueue(Batch(static_cast<float>(i))).ok());
  ASSERT_TRUE(replay.WaitUntil([&] { return replay.last_locked() == 6; }));
  EXPECT_EQ(writer->pending(), 6u);
  replay.WithholdAcks(false);  // one ack for sequence 6 covers all six
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->pending() == 0; }));
  EXPECT_EQ(writer->stats().acked_sequence, 6u);
  EXPECT_EQ(writer->held_acked(), 4u);  // resend_window
}

TEST(ReplayWriterTest, FullPendingQueueTellsTheCallerToStopStepping) {
  FakeReplay replay;
  replay.SetCredits(2);
  auto writer = ReplayWriter::Create(Options(replay)).value();
  ASSERT_TRUE(writer->Connect(kDeadline).ok());
  replay.WithholdAcks(true);
  int enqueued = 0;
  while (writer->CanEnqueue()) {
    ASSERT_TRUE(writer->Enqueue(Batch(static_cast<float>(enqueued++))).ok());
    ASSERT_TRUE(writer->Pump(milliseconds(0)).ok());
  }
  EXPECT_EQ(enqueued, 16);  // max_pending_batches
  EXPECT_EQ(writer->Enqueue(Batch(99)).code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(writer->pending(), 16u);
  replay.WithholdAcks(false);
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->CanEnqueue(); }));
  ASSERT_TRUE(writer->Flush(kDeadline).ok());
  EXPECT_EQ(replay.stored().size(), 16u);
}

TEST(ReplayWriterTest, ResendsAfterAServerRestartWithoutDuplicatesAndCountsWhatWasLost) {
  FakeReplay replay;
  replay.SetCredits(4);
  auto writer = ReplayWriter::Create(Options(replay)).value();  // resend_window 4
  ASSERT_TRUE(writer->Connect(kDeadline).ok());
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(writer->Enqueue(Batch(static_cast<float>(i))).ok());
    ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->pending() == 0; }));
  }
  // The replay restarts from a checkpoint holding sequences 1..3; the writer still holds
  // 7..10 (its resend window), so 4..6 are lost. Two more batches wait unsent.
  replay.Restart(3);
  ASSERT_TRUE(writer->Enqueue(Batch(10)).ok());
  ASSERT_TRUE(writer->Enqueue(Batch(11)).ok());
  // The next insert is answered "hello first"; the writer redoes the handshake and resends.
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->pending() == 0 && writer->stats().handshakes == 2; }));
  const auto stored = replay.stored();
  std::vector<float> markers;
  for (const auto& [sequence, marker] : stored) markers.push_back(marker);
  EXPECT_EQ(markers, (std::vector<float>{0, 1, 2, 6, 7, 8, 9, 10, 11}));
  for (size_t i = 0; i < stored.size(); ++i) EXPECT_EQ(stored[i].first, i + 1);  // consecutive, no gap
  EXPECT_EQ(replay.duplicates(), 0u);
  EXPECT_EQ(writer->stats().lost_batches, 3u);
  EXPECT_EQ(writer->stats().lost_transitions, 3u);
  EXPECT_EQ(writer->next_sequence(), 10u);
  EXPECT_EQ(writer->stats().server_instance, "instance-1");
}

TEST(ReplayWriterTest, RestartThatKeptEverythingLosesNothing) {
  FakeReplay replay;
  auto writer = ReplayWriter::Create(Options(replay)).value();
  ASSERT_TRUE(writer->Connect(kDeadline).ok());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(writer->Enqueue(Batch(static_cast<float>(i))).ok());
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->pending() == 0; }));
  replay.Restart(3);
  ASSERT_TRUE(writer->Enqueue(Batch(3)).ok());
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->pending() == 0 && writer->stats().handshakes == 2; }));
  EXPECT_EQ(replay.stored().size(), 4u);
  EXPECT_EQ(replay.duplicates(), 0u);
  EXPECT_EQ(writer->stats().lost_batches, 0u);
}

TEST(ReplayWriterTest, ReconnectsAndResendsWhenTheReplayStopsAnswering) {
  FakeReplay replay;
  auto writer = ReplayWriter::Create(Options(replay)).value();  // reply timeout 200 ms
  ASSERT_TRUE(writer->Connect(kDeadline).ok());
  replay.SetSilent(true);
  ASSERT_TRUE(writer->Enqueue(Batch(0)).ok());
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->stats().reconnects >= 1; }));
  replay.SetSilent(false);
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->pending() == 0; }));
  EXPECT_GE(writer->stats().handshakes, 2u);
  ASSERT_EQ(replay.stored().size(), 1u);
  EXPECT_EQ(replay.stored()[0].first, 1u);
}

}  // namespace
}  // namespace spirl::actor
