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
#include "tests/actor/service/fakes.h"

namespace spirl::actor {
namespace {

using std::chrono::milliseconds;
constexpr milliseconds kDeadline{5000};
using fakes::FakeReplay;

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
bool PumpUntil(ReplayWriter& w, const std::function<bool()>& pred,
               milliseconds timeout = kDeadline) {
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
  int enqueued = 0;
  while (enqueued < 10 && writer->CanEnqueue()) {
    ASSERT_TRUE(writer->Enqueue(Batch(static_cast<float>(enqueued++))).ok());
  }
  EXPECT_EQ(enqueued, 6);  // connected: one credit window in flight, one queued
  ASSERT_TRUE(replay.WaitUntil([&] { return replay.last_locked() == 3; }));
  // More pumping sends nothing more while the acks are withheld.
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(writer->Pump(milliseconds(5)).ok());
  EXPECT_EQ(writer->in_flight(), 3u);
  EXPECT_EQ(replay.stored().size(), 3u);
  replay.WithholdAcks(false);  // acks everything stored so far; the rest flows with acks
  ASSERT_TRUE(writer->Flush(kDeadline).ok());
  EXPECT_EQ(replay.stored().size(), 6u);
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
  // Connected to a replay that holds its acks back (its rate limiter), the writer stops at two
  // credit windows, well before max_pending_batches (16), so the environments pause at once.
  EXPECT_EQ(enqueued, 4);
  EXPECT_EQ(writer->Enqueue(Batch(99)).code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(writer->pending(), 4u);
  replay.WithholdAcks(false);
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->CanEnqueue(); }));
  ASSERT_TRUE(writer->Flush(kDeadline).ok());
  EXPECT_EQ(replay.stored().size(), 4u);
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
  ASSERT_TRUE(PumpUntil(*writer,
                        [&] { return writer->pending() == 0 && writer->stats().handshakes == 2; }));
  const auto stored = replay.stored();
  std::vector<float> markers;
  for (const auto& [sequence, marker] : stored) markers.push_back(marker);
  EXPECT_EQ(markers, (std::vector<float>{0, 1, 2, 6, 7, 8, 9, 10, 11}));
  for (size_t i = 0; i < stored.size(); ++i)
    EXPECT_EQ(stored[i].first, i + 1);  // consecutive, no gap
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
  ASSERT_TRUE(PumpUntil(*writer,
                        [&] { return writer->pending() == 0 && writer->stats().handshakes == 2; }));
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

TEST(ReplayWriterTest, ABatchRefusedForLoadIsResentNotFatal) {
  FakeReplay replay;
  auto writer = ReplayWriter::Create(Options(replay)).value();
  ASSERT_TRUE(writer->Connect(kDeadline).ok());
  replay.RefuseInsertsForLoad(2, "over_budget");
  ASSERT_TRUE(writer->Enqueue(Batch(0)).ok());
  ASSERT_TRUE(writer->Enqueue(Batch(1)).ok());
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->pending() == 0; }));
  EXPECT_TRUE(writer->connected());  // not failed: a load refusal is not a verdict on the data
  const auto stored = replay.stored();
  ASSERT_EQ(stored.size(), 2u);  // both, once each, in order
  EXPECT_EQ(stored[0].first, 1u);
  EXPECT_EQ(stored[1].first, 2u);
  EXPECT_GE(writer->stats().handshakes, 2u);
}

TEST(ReplayWriterTest, SlowAcksFromALiveReplayDoNotCauseAReconnect) {
  FakeReplay replay;
  auto writer = ReplayWriter::Create(Options(replay)).value();  // reply timeout 200 ms
  ASSERT_TRUE(writer->Connect(kDeadline).ok());
  replay.WithholdAcks(true);  // as a rate limiter holding acks while the learner catches up
  ASSERT_TRUE(writer->Enqueue(Batch(0)).ok());
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->stats().slow_ack_probes >= 3; }));
  EXPECT_EQ(writer->stats().reconnects, 0u);
  EXPECT_EQ(writer->stats().handshakes, 1u);
  replay.WithholdAcks(false);
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->pending() == 0; }));
  EXPECT_EQ(replay.stored().size(), 1u);
}

TEST(ReplayWriterTest, AProbeAnsweredByANewServerInstanceRedoesTheHandshakeAndResends) {
  FakeReplay replay;
  auto writer = ReplayWriter::Create(Options(replay)).value();
  ASSERT_TRUE(writer->Connect(kDeadline).ok());
  replay.WithholdAcks(true);
  ASSERT_TRUE(writer->Enqueue(Batch(0)).ok());
  ASSERT_TRUE(writer->Enqueue(Batch(1)).ok());
  ASSERT_TRUE(replay.WaitUntil([&] { return replay.last_locked() == 2; }));
  replay.Restart(0);  // lost both before acknowledging them
  replay.WithholdAcks(false);
  ASSERT_TRUE(PumpUntil(*writer, [&] { return writer->pending() == 0; }));
  EXPECT_EQ(writer->stats().handshakes, 2u);
  EXPECT_EQ(writer->stats().server_instance, "instance-1");
  const auto stored = replay.stored();
  ASSERT_EQ(stored.size(), 2u);
  EXPECT_EQ(stored[0], (std::pair<uint64_t, float>{1, 0.0f}));
  EXPECT_EQ(stored[1], (std::pair<uint64_t, float>{2, 1.0f}));
  EXPECT_EQ(writer->stats().lost_batches, 0u);
}

}  // namespace
}  // namespace spirl::actor
