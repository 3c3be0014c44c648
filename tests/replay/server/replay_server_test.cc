// ReplayServer over inproc:// with real DEALER clients (net::Socket): the handshake, acked
// and sequenced inserts, refusal of bad input while good clients keep working, rate-limited
// and pipelined sampling, stats, and checkpoints across restarts.

#include "replay/server/replay_server.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include "common/config/service_config.h"
#include "common/config/text_config.h"
#include "common/io/atomic_file.h"
#include "common/io/temp_dir.h"
#include "common/net/curve_keys.h"
#include "common/net/protocol.h"
#include "replay/server/insert_log.h"

namespace spirl::replay {
namespace {

using std::chrono::milliseconds;
constexpr milliseconds kReplyTimeout(5000);

proto::EnvSpec Spec() {
  proto::EnvSpec s;
  s.set_obs_dim(6);
  s.set_action_dim(3);
  s.set_horizon(10);
  return s;
}

// A small table: capacity 1000, samples_per_insert 1, sampling from 10 items, +-2 items slack.
proto::ServiceConfig TestConfig(const std::string& run_dir,
                                const std::string& sampler = "uniform") {
  auto c = config::ParseTextConfig<proto::ServiceConfig>(
      R"(train { skill_model: "unused" replay_capacity: 1000 }
         replay { samples_per_insert: 1 min_size_to_sample: 10 error_buffer: 2 checkpoint_every_s: 3600 })",
      "<test>");
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  c->mutable_train()->mutable_run()->set_run_dir(run_dir);
  c->mutable_replay()->set_sampler(sampler);
  const Status s = config::ValidateServiceConfig(&*c);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return *c;
}

proto::Message Batch(uint64_t sequence, uint32_t count, float base = 0.0f, uint64_t version = 1,
                     const proto::EnvSpec& spec = Spec()) {
  proto::Message m;
  proto::InsertBatch* b = m.mutable_insert();
  b->set_sequence(sequence);
  b->set_count(count);
  for (uint32_t i = 0; i < count; ++i) {
    for (uint32_t j = 0; j < spec.obs_dim(); ++j) {
      b->add_obs(base + static_cast<float>(i));
      b->add_next_obs(base + static_cast<float>(i) + 0.5f);
    }
    for (uint32_t j = 0; j < spec.action_dim(); ++j) b->add_action(0.25f);
    b->add_reward(1.0f);
    b->add_done(0.0f);
    b->add_env_steps(10);
    b->add_policy_version(version);
  }
  return m;
}

proto::Message SampleRequest(uint64_t id, uint32_t batch_size, uint64_t policy_version = 1) {
  proto::Message m;
  m.mutable_sample_request()->set_request_id(id);
  m.mutable_sample_request()->set_batch_size(batch_size);
  m.mutable_sample_request()->set_policy_version(policy_version);
  return m;
}

// One DEALER peer of the server.
class Client {
 public:
  Client(zmq::context_t* context, const std::string& endpoint)
      : socket_(zmq::socket_type::dealer, {}, context) {
    EXPECT_TRUE(socket_.Connect(endpoint).ok());
  }
  void Send(const proto::Message& m) { ASSERT_TRUE(socket_.Send(m, {}, /*dont_wait=*/false).ok()); }
  void SendBytes(std::string_view bytes) { ASSERT_TRUE(socket_.SendBytes(bytes, {}, false).ok()); }
  proto::Message Next() {
    std::optional<net::Received> r = socket_.Receive(kReplyTimeout);
    EXPECT_TRUE(r.has_value()) << "no reply within " << kReplyTimeout.count() << " ms";
    if (!r) return net::MakeError("test: no reply");
    EXPECT_TRUE(r->status.ok()) << r->status.ToString();
    return r->message;
  }
  proto::HelloReply Hello(proto::Role role, const std::string& id, const std::string& fingerprint,
                          const proto::EnvSpec& env = Spec()) {
    Send(net::MakeHello(role, id, env, fingerprint));
    proto::Message reply = Next();
    EXPECT_TRUE(reply.has_hello_reply()) << reply.DebugString();
    return reply.hello_reply();
  }
  proto::InsertAck Insert(const proto::Message& batch) {
    Send(batch);
    proto::Message reply = Next();
    EXPECT_TRUE(reply.has_insert_ack()) << reply.DebugString();
    return reply.insert_ack();
  }
  std::string ExpectError(const proto::Message& m) {
    Send(m);
    proto::Message reply = Next();
    EXPECT_TRUE(reply.has_error()) << reply.DebugString();
    return reply.error().reason();
  }
  proto::Stats Stats() {
    proto::Message m;
    m.mutable_stats_request();
    Send(m);
    proto::Message reply = Next();
    EXPECT_TRUE(reply.has_stats()) << reply.DebugString();
    return reply.stats();
  }
  net::Socket& socket() { return socket_; }

 private:
  net::Socket socket_;
};

class ReplayServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto dir = io::TempDirectory::Create("spirl_replay_server_");
    ASSERT_TRUE(dir.ok());
    dir_ = std::make_unique<io::TempDirectory>(std::move(dir).value());
    config_ = TestConfig(dir_->path());
  }

  void StartServer() {
    ReplayServerOptions options;
    options.context = &context_;
    options.bind = "inproc://replay-" + std::to_string(++instance_);
    options.seed = 7;
    options.session_idle_timeout = session_idle_timeout_;
    options.max_queued_bytes = max_queued_bytes_;
    auto server = ReplayServer::Create(config_, options);
    ASSERT_TRUE(server.ok()) << server.status().ToString();
    server_ = std::move(server).value();
    auto endpoint = server_->Start();
    ASSERT_TRUE(endpoint.ok()) << endpoint.status().ToString();
    endpoint_ = *endpoint;
  }

  std::unique_ptr<Client> NewClient() { return std::make_unique<Client>(&context_, endpoint_); }
  std::unique_ptr<Client> Actor(const std::string& id = "actor-0") {
    auto c = NewClient();
    proto::HelloReply r = c->Hello(proto::ACTOR, id, server_->config_fingerprint());
    EXPECT_TRUE(r.accepted()) << r.reason();
    return c;
  }
  std::unique_ptr<Client> Learner() {
    auto c = NewClient();
    proto::HelloReply r = c->Hello(proto::LEARNER, "learner", server_->config_fingerprint());
    EXPECT_TRUE(r.accepted()) << r.reason();
    return c;
  }
  // Inserts batches sequence first..last of `per_batch` transitions, each acked.
  void Fill(Client& actor, uint64_t first, uint64_t last, uint32_t per_batch) {
    for (uint64_t s = first; s <= last; ++s) {
      const proto::InsertAck ack = actor.Insert(Batch(s, per_batch));
      EXPECT_EQ(ack.sequence(), s);
      EXPECT_FALSE(ack.duplicate());
    }
  }

  zmq::context_t context_{1};
  std::unique_ptr<io::TempDirectory> dir_;
  proto::ServiceConfig config_;
  std::unique_ptr<ReplayServer> server_;
  std::string endpoint_;
  int instance_ = 0;
  milliseconds session_idle_timeout_{std::chrono::minutes(5)};
  int64_t max_queued_bytes_ = 0;
};

// Polls `condition` until it holds or 10 s pass; returns whether it held.
template <typename Condition>
bool WaitFor(Condition condition) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(milliseconds(5));
  }
  return true;
}

TEST_F(ReplayServerTest, AcceptedHelloCarriesCreditsInstanceAndLastSequence) {
  StartServer();
  auto client = NewClient();
  const proto::HelloReply r = client->Hello(proto::ACTOR, "actor-0", server_->config_fingerprint());
  EXPECT_TRUE(r.accepted()) << r.reason();
  EXPECT_EQ(r.protocol_version(), net::kProtocolVersion);
  EXPECT_EQ(r.last_sequence(), 0u);
  EXPECT_EQ(r.credits(), config_.replay().credits());
  EXPECT_EQ(r.server_instance(), server_->server_instance());
  EXPECT_FALSE(r.server_instance().empty());
  ASSERT_TRUE(server_->env_spec().has_value());
  EXPECT_EQ(server_->env_spec()->obs_dim(), 6u);
}

TEST_F(ReplayServerTest, HellosWithAnotherVersionFingerprintOrSpecAreRefusedAndCounted) {
  StartServer();
  auto client = NewClient();
  proto::Message hello =
      net::MakeHello(proto::ACTOR, "actor-0", Spec(), server_->config_fingerprint());
  hello.mutable_hello()->set_protocol_version(net::kProtocolVersion + 1);
  client->Send(hello);
  proto::HelloReply r = client->Next().hello_reply();
  EXPECT_FALSE(r.accepted());
  EXPECT_NE(r.reason().find("protocol version"), std::string::npos) << r.reason();

  r = client->Hello(proto::ACTOR, "actor-0", "0123456789abcdef");
  EXPECT_FALSE(r.accepted());
  EXPECT_NE(r.reason().find("fingerprint"), std::string::npos) << r.reason();

  Actor("actor-0");  // fixes the spec
  proto::EnvSpec other = Spec();
  other.set_obs_dim(7);
  r = client->Hello(proto::LEARNER, "learner", server_->config_fingerprint(), other);
  EXPECT_FALSE(r.accepted());
  EXPECT_NE(r.reason().find("differs from the replay's"), std::string::npos) << r.reason();

  // A refused client is not served.
  EXPECT_EQ(client->ExpectError(SampleRequest(1, 1)), "hello first");
  const proto::Stats stats = client->Stats();
  EXPECT_EQ(stats.rejected().at("refused_hello"), 3u);
  EXPECT_EQ(stats.rejected().at("no_hello"), 1u);
}

TEST_F(ReplayServerTest, InsertsAreAckedCumulativelyAndCounted) {
  StartServer();
  auto actor = Actor();
  Fill(*actor, 1, 3, 4);
  const proto::Stats stats = actor->Stats();
  EXPECT_EQ(stats.size(), 12u);
  EXPECT_EQ(stats.inserted_transitions(), 12u);
  EXPECT_EQ(stats.inserted_env_steps(), 120u);
  EXPECT_EQ(stats.clients(), 1u);
  // A new connection of the same actor resumes after the last stored batch.
  auto again = NewClient();
  EXPECT_EQ(again->Hello(proto::ACTOR, "actor-0", server_->config_fingerprint()).last_sequence(),
            3u);
}

TEST_F(ReplayServerTest, StatsReportTheNewestPolicyVersionInserted) {
  StartServer();
  auto actor = Actor();
  EXPECT_EQ(actor->Stats().newest_policy_version(), 0u);
  actor->Insert(Batch(1, 2, 0.0f, /*version=*/3));
  actor->Insert(Batch(2, 2, 0.0f, /*version=*/7));
  actor->Insert(Batch(3, 2, 0.0f, /*version=*/5));  // an older actor's data does not lower it
  EXPECT_EQ(actor->Stats().newest_policy_version(), 7u);
}

TEST_F(ReplayServerTest, ADuplicateResendIsAckedAsDuplicateAndDropped) {
  StartServer();
  auto actor = Actor();
  Fill(*actor, 1, 2, 5);
  const proto::InsertAck ack = actor->Insert(Batch(2, 5));
  EXPECT_EQ(ack.sequence(), 2u);
  EXPECT_TRUE(ack.duplicate());
  const proto::Stats stats = actor->Stats();
  EXPECT_EQ(stats.size(), 10u);
  EXPECT_EQ(stats.duplicates_dropped(), 1u);
}

TEST_F(ReplayServerTest, ASequenceGapIsRefusedNamingTheExpectedSequence) {
  StartServer();
  auto actor = Actor();
  Fill(*actor, 1, 1, 2);
  EXPECT_EQ(actor->ExpectError(Batch(3, 2)), "expected sequence 2");
  Fill(*actor, 2, 2, 2);  // the resend from 2 is stored
  const proto::Stats stats = actor->Stats();
  EXPECT_EQ(stats.size(), 4u);
  EXPECT_EQ(stats.rejected().at("sequence_gap"), 1u);
}

TEST_F(ReplayServerTest, BadInputIsRejectedByReasonWhileAGoodClientKeepsWorking) {
  StartServer();
  auto good = Actor("actor-0");
  auto bad = Actor("actor-1");
  Fill(*good, 1, 1, 2);

  bad->SendBytes("\xff\xff\xff garbage that is not a protobuf");
  EXPECT_TRUE(bad->Next().has_error());
  zmq::socket_t& raw = bad->socket().raw();  // two payload frames
  raw.send(zmq::str_buffer("a"), zmq::send_flags::sndmore);
  raw.send(zmq::str_buffer("b"), zmq::send_flags::none);
  EXPECT_TRUE(bad->Next().has_error());
  bad->SendBytes("");  // parses, but has no body
  EXPECT_TRUE(bad->Next().has_error());

  proto::Message short_obs = Batch(1, 3);
  short_obs.mutable_insert()->mutable_obs()->RemoveLast();
  EXPECT_NE(bad->ExpectError(short_obs).find("obs has"), std::string::npos);
  proto::Message wrong_count = Batch(1, 3);
  wrong_count.mutable_insert()->set_count(4);
  bad->ExpectError(wrong_count);
  proto::Message nan = Batch(1, 3);
  nan.mutable_insert()->set_reward(1, std::numeric_limits<float>::quiet_NaN());
  EXPECT_NE(bad->ExpectError(nan).find("reward[1]"), std::string::npos);
  proto::Message inf = Batch(1, 3);
  inf.mutable_insert()->set_next_obs(0, std::numeric_limits<float>::infinity());
  bad->ExpectError(inf);
  proto::Message short_discount = Batch(1, 3);
  short_discount.mutable_insert()->add_discount(0.9f);  // 1 of 3
  EXPECT_NE(bad->ExpectError(short_discount).find("discount has 1"), std::string::npos);
  proto::Message zero_discount = Batch(1, 2);
  zero_discount.mutable_insert()->add_discount(0.9f);
  zero_discount.mutable_insert()->add_discount(0.0f);
  EXPECT_NE(bad->ExpectError(zero_discount).find("discount[1]"), std::string::npos);
  auto stranger = NewClient();
  EXPECT_EQ(stranger->ExpectError(Batch(1, 1)), "hello first");

  Fill(*good, 2, 3, 2);
  const proto::Stats stats = good->Stats();
  EXPECT_EQ(stats.rejected().at("malformed"), 3u);
  EXPECT_EQ(stats.rejected().at("bad_shape"), 3u);
  EXPECT_EQ(stats.rejected().at("not_finite"), 2u);
  EXPECT_EQ(stats.rejected().at("bad_value"), 1u);
  EXPECT_EQ(stats.rejected().at("no_hello"), 1u);
  EXPECT_EQ(stats.size(), 6u);  // nothing of the bad client's was stored
  EXPECT_EQ(bad->Hello(proto::ACTOR, "actor-1", server_->config_fingerprint()).last_sequence(), 0u);
}

TEST_F(ReplayServerTest, SamplingWaitsForMinSizeThenFollowsSamplesPerInsert) {
  StartServer();
  auto actor = Actor();
  auto learner = Learner();
  Fill(*actor, 1, 1, 5);
  learner->Send(SampleRequest(1, 1, /*policy_version=*/4));  // 5 items < min_size_to_sample 10
  Fill(*actor, 2, 2, 5);
  proto::Message reply = learner->Next();
  ASSERT_TRUE(reply.has_sample_batch()) << reply.DebugString();
  EXPECT_GE(reply.sample_batch().table_size(), 10u);  // drawn only once 10 items were in

  // spi 1 and error_buffer 2 allow inserts * 1 - samples >= 10 - 2: two samples per ten
  // items, then one per insert.
  learner->Send(SampleRequest(2, 1, 4));
  reply = learner->Next();
  ASSERT_TRUE(reply.has_sample_batch());
  EXPECT_EQ(reply.sample_batch().table_size(), 10u);
  learner->Send(SampleRequest(3, 2, 4));  // would make 4 samples from 10 inserts
  Fill(*actor, 3, 3, 2);
  reply = learner->Next();
  ASSERT_TRUE(reply.has_sample_batch());
  const proto::SampleBatch& b = reply.sample_batch();
  EXPECT_EQ(b.request_id(), 3u);
  EXPECT_EQ(b.table_size(), 12u);  // it had to wait for the third batch
  EXPECT_EQ(b.count(), 2u);
  EXPECT_EQ(b.obs_size(), 12);
  EXPECT_EQ(b.action_size(), 6);
  EXPECT_EQ(b.key_size(), 2);
  EXPECT_EQ(b.policy_version_size(), 2);
  EXPECT_NEAR(b.probability(0), 1.0 / 12.0, 1e-12);
  EXPECT_GE(b.inserted_env_steps(), 100u);
  const proto::Stats stats = learner->Stats();
  EXPECT_EQ(stats.sampled_transitions(), 4u);
  EXPECT_DOUBLE_EQ(stats.mean_staleness(), 3.0);  // learner version 4, items version 1
}

TEST_F(ReplayServerTest, PipelinedSampleRequestsAreAnsweredInOrder) {
  config_.mutable_replay()->set_error_buffer(1000);
  StartServer();
  auto actor = Actor();
  auto learner = Learner();
  Fill(*actor, 1, 2, 8);
  for (uint64_t id = 1; id <= 6; ++id) learner->Send(SampleRequest(id * 10, 3));
  for (uint64_t id = 1; id <= 6; ++id) {
    const proto::Message reply = learner->Next();
    ASSERT_TRUE(reply.has_sample_batch()) << reply.DebugString();
    EXPECT_EQ(reply.sample_batch().request_id(), id * 10);
    EXPECT_EQ(reply.sample_batch().count(), 3u);
  }
}

TEST_F(ReplayServerTest, SampledTransitionsAreTheInsertedOnes) {
  config_.mutable_replay()->set_error_buffer(1000);
  StartServer();
  auto actor = Actor();
  auto learner = Learner();
  for (uint64_t s = 1; s <= 10; ++s)
    actor->Insert(Batch(s, 1, /*base=*/100.0f * static_cast<float>(s), s));
  learner->Send(SampleRequest(1, 20, 10));
  const proto::SampleBatch b = learner->Next().sample_batch();
  ASSERT_EQ(b.count(), 20u);
  for (int i = 0; i < 20; ++i) {
    const uint64_t version = b.policy_version(i);  // batch s holds obs 100 s, version s
    EXPECT_EQ(b.obs(6 * i), 100.0f * static_cast<float>(version));
    EXPECT_EQ(b.next_obs(6 * i + 5), 100.0f * static_cast<float>(version) + 0.5f);
    EXPECT_EQ(b.action(3 * i + 2), 0.25f);
    EXPECT_EQ(b.reward(i), 1.0f);
    EXPECT_EQ(b.key(i), version);  // one item per batch: key s
  }
  EXPECT_EQ(b.discount_size(), 0);  // one-step items only: no discounts on the wire
}

TEST_F(ReplayServerTest, APrioritizedSamplerServesNewItemsAtEqualPriority) {
  config_ = TestConfig(dir_->path(), "prioritized");
  StartServer();
  auto actor = Actor();
  auto learner = Learner();
  Fill(*actor, 1, 2, 5);
  learner->Send(SampleRequest(1, 2));
  const proto::SampleBatch b = learner->Next().sample_batch();
  ASSERT_EQ(b.count(), 2u);
  EXPECT_NEAR(b.probability(0), 0.1, 1e-9);
}

TEST_F(ReplayServerTest, StatsNeedNoHello) {
  StartServer();
  auto observer = NewClient();
  const proto::Stats stats = observer->Stats();
  EXPECT_EQ(stats.server_instance(), server_->server_instance());
  EXPECT_EQ(stats.capacity(), 1000u);
  EXPECT_EQ(stats.size(), 0u);
}

TEST_F(ReplayServerTest, ARestartRestoresItemsSequencesAndCountersFromTheCheckpoint) {
  StartServer();
  const std::string first_instance = server_->server_instance();
  {
    auto actor = Actor();
    auto learner = Learner();
    Fill(*actor, 1, 3, 4);
    learner->Send(SampleRequest(1, 4));  // 12 inserts - 4 samples: the limiter's lower edge
    ASSERT_TRUE(learner->Next().has_sample_batch());
    EXPECT_TRUE(actor->Insert(Batch(3, 4)).duplicate());
  }
  ASSERT_TRUE(server_->Stop().ok());
  EXPECT_EQ(server_->GetStats().checkpoints(), 1u);
  server_.reset();

  StartServer();
  EXPECT_NE(server_->server_instance(), first_instance);
  auto actor = NewClient();
  const proto::HelloReply hello =
      actor->Hello(proto::ACTOR, "actor-0", server_->config_fingerprint());
  ASSERT_TRUE(hello.accepted()) << hello.reason();
  EXPECT_EQ(hello.last_sequence(), 3u);
  proto::Stats stats = actor->Stats();
  EXPECT_EQ(stats.size(), 12u);
  EXPECT_EQ(stats.inserted_transitions(), 12u);
  EXPECT_EQ(stats.inserted_env_steps(), 120u);
  EXPECT_EQ(stats.duplicates_dropped(), 1u);
  EXPECT_EQ(stats.last_checkpoint_inserts(), 12u);
  // A resend is a duplicate iff it was in the checkpoint.
  EXPECT_TRUE(actor->Insert(Batch(3, 4)).duplicate());
  EXPECT_FALSE(actor->Insert(Batch(4, 4)).duplicate());
  stats = actor->Stats();
  EXPECT_EQ(stats.size(), 16u);
  // The restored env spec holds: a learner of another task is refused.
  proto::EnvSpec other = Spec();
  other.set_action_dim(9);
  EXPECT_FALSE(NewClient()
                   ->Hello(proto::LEARNER, "learner", server_->config_fingerprint(), other)
                   .accepted());
  // The rate limiter resumed (4 samples before the restart): 16 inserts allow 4 more.
  auto learner = Learner();
  learner->Send(SampleRequest(2, 4));
  const proto::SampleBatch b = learner->Next().sample_batch();
  EXPECT_EQ(b.count(), 4u);
  EXPECT_EQ(b.table_size(), 16u);
}

TEST_F(ReplayServerTest, AnInsertCutShortByStopIsLeftOutOfTheCheckpoint) {
  // min size 10, buffer 2: without samples, inserts stop at 12 items.
  StartServer();
  {
    auto actor = Actor();
    Fill(*actor, 1, 1, 8);
    actor->Send(Batch(2, 8));  // stores 4 of 8, then blocks on the rate limiter
    const Clock::time_point deadline = Clock::now() + kReplyTimeout;
    while (server_->GetStats().size() < 12 && Clock::now() < deadline) std::this_thread::yield();
    ASSERT_EQ(server_->GetStats().size(), 12u);
  }
  ASSERT_TRUE(server_->Stop().ok());
  server_.reset();

  StartServer();
  auto actor = NewClient();
  EXPECT_EQ(actor->Hello(proto::ACTOR, "actor-0", server_->config_fingerprint()).last_sequence(),
            1u);
  EXPECT_EQ(actor->Stats().size(), 8u);
  EXPECT_EQ(actor->Stats().inserted_transitions(), 8u);
}

TEST_F(ReplayServerTest, PeriodicCheckpointsAreWrittenWhileInsertsAndSamplesGoOn) {
  config_.mutable_replay()->set_checkpoint_every_s(1);
  config_.mutable_replay()->set_error_buffer(1e12);  // sampling for a second never blocks
  StartServer();
  auto actor = Actor();
  auto learner = Learner();
  Fill(*actor, 1, 2, 5);
  const Clock::time_point deadline = Clock::now() + std::chrono::seconds(10);
  while (server_->GetStats().checkpoints() == 0 && Clock::now() < deadline) {
    learner->Send(SampleRequest(1, 1));  // keeps being served meanwhile
    ASSERT_TRUE(learner->Next().has_sample_batch());
  }
  ASSERT_GE(server_->GetStats().checkpoints(), 1u);
  EXPECT_EQ(server_->GetStats().last_checkpoint_inserts(), 10u);
  auto checkpoint = ReadReplayCheckpoint(server_->checkpoint_path());
  ASSERT_TRUE(checkpoint.ok()) << checkpoint.status().ToString();
  ASSERT_TRUE(checkpoint->has_value());
  EXPECT_EQ((*checkpoint)->table.items.size(), 10u);
  EXPECT_EQ((*checkpoint)->last_sequence.at("actor-0"), 2u);
  Fill(*actor, 3, 3, 5);
}

TEST_F(ReplayServerTest, ACorruptCheckpointIsRefusedNamingTheFile) {
  StartServer();
  {
    auto actor = Actor();
    Fill(*actor, 1, 2, 3);
  }
  ASSERT_TRUE(server_->Stop().ok());
  const std::string path = server_->checkpoint_path();
  EXPECT_EQ(path, dir_->path() + "/replay/checkpoint.spirlrb");
  server_.reset();

  auto bytes = io::ReadFile(path);
  ASSERT_TRUE(bytes.ok());
  ASSERT_TRUE(
      io::WriteFileAtomically(path, bytes->substr(0, bytes->size() - 5)).ok());  // truncated
  ReplayServerOptions options;
  options.context = &context_;
  auto server = ReplayServer::Create(config_, options);
  ASSERT_FALSE(server.ok());
  EXPECT_EQ(server.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(server.status().message().find(path), std::string::npos) << server.status().ToString();

  std::string flipped = *bytes;
  flipped[flipped.size() / 2] ^= 1;
  ASSERT_TRUE(io::WriteFileAtomically(path, flipped).ok());
  server = ReplayServer::Create(config_, options);
  ASSERT_FALSE(server.ok());
  EXPECT_NE(server.status().message().find("checksum"), std::string::npos)
      << server.status().ToString();
}

TEST_F(ReplayServerTest, StopReturnsPromptlyWithALearnerBlockedOnTheRateLimiter) {
  StartServer();
  auto learner = Learner();
  learner->Send(SampleRequest(1, 5));           // the table is empty: the sampler blocks
  const proto::Stats stats = learner->Stats();  // the server still answers meanwhile
  EXPECT_EQ(stats.size(), 0u);
  EXPECT_TRUE(server_->Stop().ok());
  EXPECT_EQ(server_->GetStats().checkpoints(), 1u);
}

TEST_F(ReplayServerTest, ServesOverTcpLoopbackOnAPortTheOsPicks) {
  ReplayServerOptions options;
  options.bind = "tcp://127.0.0.1:*";
  options.context = &context_;
  auto server = ReplayServer::Create(config_, options);
  ASSERT_TRUE(server.ok());
  auto endpoint = (*server)->Start();
  ASSERT_TRUE(endpoint.ok()) << endpoint.status().ToString();
  EXPECT_EQ(endpoint->rfind("tcp://127.0.0.1:", 0), 0u) << *endpoint;
  EXPECT_EQ(endpoint->find('*'), std::string::npos) << *endpoint;
  Client client(&context_, *endpoint);
  EXPECT_TRUE(client.Hello(proto::ACTOR, "actor-0", (*server)->config_fingerprint()).accepted());
  EXPECT_TRUE(client.Insert(Batch(1, 2)).sequence() == 1u);
}

TEST_F(ReplayServerTest, AnIdleSessionExpiresAndItsClientMustSayHelloAgain) {
  session_idle_timeout_ = milliseconds(200);
  StartServer();
  auto actor = Actor();
  Fill(*actor, 1, 2, 3);
  EXPECT_EQ(server_->open_sessions(), 1u);
  ASSERT_TRUE(WaitFor([&] { return server_->expired_sessions() >= 1; }))
      << "the idle session never expired";
  EXPECT_EQ(server_->open_sessions(), 0u);
  EXPECT_EQ(actor->ExpectError(Batch(3, 3)), "hello first");
  const proto::HelloReply again =
      actor->Hello(proto::ACTOR, "actor-0", server_->config_fingerprint());
  ASSERT_TRUE(again.accepted()) << again.reason();
  EXPECT_EQ(again.last_sequence(), 2u);  // the client's sequences outlive its session
  EXPECT_EQ(actor->Insert(Batch(3, 3)).sequence(), 3u);
  EXPECT_EQ(server_->GetStats().inserted_transitions(), 9u);
}

TEST_F(ReplayServerTest, SessionsOfManyAbandonedConnectionsAreForgotten) {
  session_idle_timeout_ = milliseconds(200);
  StartServer();
  constexpr int kConnections = 50;
  for (int i = 0; i < kConnections; ++i) {
    auto actor = Actor("actor-" + std::to_string(i % 4));  // closed at the end of the iteration
  }
  ASSERT_TRUE(WaitFor([&] { return server_->open_sessions() == 0; }))
      << server_->open_sessions() << " sessions still open";
  EXPECT_EQ(server_->expired_sessions(), static_cast<uint64_t>(kConnections));
}

TEST_F(ReplayServerTest, ASessionInUseDoesNotExpire) {
  // Long enough that a loaded CI machine (ctest -j, sanitisers, steal time) does not stall
  // the busy client past it between two of its round trips.
  session_idle_timeout_ = milliseconds(2000);
  StartServer();
  auto idle = Actor("actor-0");
  auto busy = Actor("actor-1");
  // The idle client's expiry is the clock: until then the busy one keeps talking (a
  // deadline, not a count of round trips: inproc round trips are fast on an idle machine).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (server_->expired_sessions() == 0) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "the idle session never expired";
    EXPECT_EQ(busy->Stats().server_instance(), server_->server_instance());
  }
  EXPECT_EQ(server_->expired_sessions(), 1u);
  EXPECT_EQ(server_->open_sessions(), 1u);
  EXPECT_EQ(busy->Insert(Batch(1, 2)).sequence(), 1u);  // still accepted, no new hello
  EXPECT_EQ(idle->ExpectError(Batch(1, 2)), "hello first");
}

// ---------------------------------------------------------------------------------------
// Durable acks, limits, fairness, the pinned spec and roles (docs/protocol.md).

// What a kill -9 at this moment leaves on disk: the replay's files as they are now (a killed
// process's writes stay in the page cache; only the process is gone).
void CopyReplayFiles(const std::string& run_dir, const std::string& to_run_dir) {
  std::filesystem::create_directories(to_run_dir);
  std::filesystem::copy(
      std::filesystem::path(run_dir) / "replay", std::filesystem::path(to_run_dir) / "replay",
      std::filesystem::copy_options::recursive | std::filesystem::copy_options::overwrite_existing);
}

// samples_per_insert so small that inserts never wait for a learner.
void LetInsertsRun(proto::ServiceConfig* config) {
  config->mutable_replay()->set_samples_per_insert(0.001);
  config->mutable_replay()->set_error_buffer(1e6);
}

TEST_F(ReplayServerTest, EveryAcknowledgedBatchSurvivesAKillAtThatMoment) {
  LetInsertsRun(&config_);
  config_.mutable_replay()->set_checkpoint_every_s(1);
  StartServer();
  auto actor = Actor();
  Fill(*actor, 1, 5, 4);
  // A periodic checkpoint: it takes batches 1..5 and the log starts a new segment.
  ASSERT_TRUE(WaitFor([&] { return server_->GetStats().checkpoints() >= 1; }));
  Fill(*actor, 6, 9, 4);
  const std::string killed = dir_->File("killed_run");
  CopyReplayFiles(dir_->path(), killed);  // right after the 9th ack
  EXPECT_GE(server_->GetStats().log_syncs(), 1u);

  // A server on what the kill left: every acknowledged batch is there.
  config_.mutable_train()->mutable_run()->set_run_dir(killed);
  server_.reset();  // (the original's own final checkpoint goes to the original directory)
  StartServer();
  auto again = NewClient();
  const proto::HelloReply hello =
      again->Hello(proto::ACTOR, "actor-0", server_->config_fingerprint());
  ASSERT_TRUE(hello.accepted()) << hello.reason();
  EXPECT_EQ(hello.last_sequence(), 9u);
  proto::Stats stats = again->Stats();
  EXPECT_EQ(stats.size(), 36u);
  EXPECT_EQ(stats.inserted_transitions(), 36u);
  EXPECT_EQ(stats.inserted_env_steps(), 360u);
  EXPECT_GE(stats.log_replayed_batches(), 4u);  // 6..9 at least came from the log
  EXPECT_TRUE(again->Insert(Batch(9, 4)).duplicate());
  EXPECT_FALSE(again->Insert(Batch(10, 4)).duplicate());
  // And the values: what comes back is what was inserted (base 0: obs rows 0..3).
  auto learner = Learner();
  learner->Send(SampleRequest(1, 8));
  const proto::SampleBatch b = learner->Next().sample_batch();
  ASSERT_EQ(b.count(), 8u);
  for (int i = 0; i < 8; ++i) {
    const float v = b.obs(i * 6);
    EXPECT_TRUE(v == 0.0f || v == 1.0f || v == 2.0f || v == 3.0f) << v;
    EXPECT_EQ(b.next_obs(i * 6), v + 0.5f);
  }
}

// n-step transitions: the discount goes into the record, survives the insert log (a kill
// right after the acks) and comes back with each item; one-step items get gamma beside them.
TEST_F(ReplayServerTest, NStepDiscountsSurviveAKillAndComeBackWithGammaForOneStepItems) {
  LetInsertsRun(&config_);
  config_.mutable_train()->mutable_agent()->set_gamma(0.9f);
  StartServer();
  auto actor = Actor();
  ASSERT_FALSE(actor->Insert(Batch(1, 5, /*base=*/100.0f, /*version=*/1)).duplicate());
  proto::Message k_step = Batch(2, 5, /*base=*/200.0f, /*version=*/2);
  for (int i = 0; i < 5; ++i) k_step.mutable_insert()->add_discount(0.25f + 0.125f * i);
  ASSERT_FALSE(actor->Insert(k_step).duplicate());
  const std::string killed = dir_->File("killed_run");
  CopyReplayFiles(dir_->path(), killed);  // no checkpoint yet: both batches are in the log

  config_.mutable_train()->mutable_run()->set_run_dir(killed);
  server_.reset();
  StartServer();
  EXPECT_EQ(server_->GetStats().size(), 10u);
  auto learner = Learner();
  learner->Send(SampleRequest(1, 40));
  const proto::SampleBatch b = learner->Next().sample_batch();
  ASSERT_EQ(b.count(), 40u);
  ASSERT_EQ(b.discount_size(), 40);
  int k_step_items = 0;
  for (int i = 0; i < 40; ++i) {
    const float row = b.obs(6 * i) - 100.0f * static_cast<float>(b.policy_version(i));
    if (b.policy_version(i) == 2) {
      ++k_step_items;
      EXPECT_EQ(b.discount(i), 0.25f + 0.125f * row) << "item " << i;
    } else {
      EXPECT_EQ(b.discount(i), 0.9f) << "item " << i;
    }
  }
  EXPECT_GT(k_step_items, 0);
  EXPECT_LT(k_step_items, 40);
}

TEST_F(ReplayServerTest, WithoutDurableAcksAKillLosesWhatCameAfterTheCheckpoint) {
  // The same kill, with the log off: the test above can fail.
  LetInsertsRun(&config_);
  config_.mutable_replay()->set_durable_acks(false);
  StartServer();
  auto actor = Actor();
  Fill(*actor, 1, 4, 4);
  const std::string killed = dir_->File("killed_run");
  std::filesystem::create_directories(std::filesystem::path(dir_->path()) / "replay");
  CopyReplayFiles(dir_->path(), killed);
  config_.mutable_train()->mutable_run()->set_run_dir(killed);
  server_.reset();
  StartServer();
  auto again = NewClient();
  EXPECT_EQ(again->Hello(proto::ACTOR, "actor-0", server_->config_fingerprint()).last_sequence(),
            0u);
  EXPECT_EQ(again->Stats().size(), 0u);
}

TEST_F(ReplayServerTest, ATornLogTailIsCutAndTheAcknowledgedBatchesBeforeItKept) {
  LetInsertsRun(&config_);
  StartServer();
  auto actor = Actor();
  Fill(*actor, 1, 3, 4);
  const std::string killed = dir_->File("killed_run");
  CopyReplayFiles(dir_->path(), killed);
  const std::string log_dir = (std::filesystem::path(killed) / "replay").string();
  const std::vector<uint64_t> segments = ListInsertLogSegments(log_dir);
  ASSERT_EQ(segments.size(), 1u);
  {
    // Half a record: the length and checksum of an append the kill interrupted.
    std::ofstream out(InsertLogSegmentPath(log_dir, segments.back()),
                      std::ios::binary | std::ios::app);
    out.write("\x40\x00\x00\x00\x12\x34", 6);
  }
  config_.mutable_train()->mutable_run()->set_run_dir(killed);
  server_.reset();
  StartServer();
  auto again = NewClient();
  EXPECT_EQ(again->Hello(proto::ACTOR, "actor-0", server_->config_fingerprint()).last_sequence(),
            3u);
  EXPECT_EQ(again->Stats().size(), 12u);
}

TEST_F(ReplayServerTest, ACleanStopLeavesOneEmptyLogSegmentBesideTheCheckpoint) {
  LetInsertsRun(&config_);
  StartServer();
  auto actor = Actor();
  Fill(*actor, 1, 3, 4);
  ASSERT_TRUE(server_->Stop().ok());
  const std::string log_dir = (std::filesystem::path(dir_->path()) / "replay").string();
  const std::vector<uint64_t> segments = ListInsertLogSegments(log_dir);
  ASSERT_EQ(segments.size(), 1u);  // the older ones are in the checkpoint and were deleted
  auto replayed = ReplayInsertLog(log_dir, 0, [](LoggedBatch&&) { return OkStatus(); });
  ASSERT_TRUE(replayed.ok()) << replayed.status().ToString();
  EXPECT_EQ(replayed->batches, 0u);
}

TEST_F(ReplayServerTest, APinnedSpecRefusesEveryOtherSpecEvenFromTheFirstClient) {
  *config_.mutable_replay()->mutable_env_spec() = Spec();
  StartServer();
  ASSERT_TRUE(server_->env_spec().has_value());
  proto::EnvSpec rogue;
  rogue.set_obs_dim(5);
  rogue.set_action_dim(3);
  rogue.set_horizon(1);
  auto client = NewClient();
  const proto::HelloReply r =
      client->Hello(proto::ACTOR, "rogue", server_->config_fingerprint(), rogue);
  EXPECT_FALSE(r.accepted());
  EXPECT_NE(r.reason().find("obs_dim 5"), std::string::npos) << r.reason();
  EXPECT_NE(r.reason().find("obs_dim 6"), std::string::npos) << r.reason();
  EXPECT_NE(r.reason().find("pinned"), std::string::npos) << r.reason();
  // The real actors are served, and the hello tells them the spec.
  auto actor = NewClient();
  const proto::HelloReply ok = actor->Hello(proto::ACTOR, "actor-0", server_->config_fingerprint());
  ASSERT_TRUE(ok.accepted()) << ok.reason();
  EXPECT_EQ(ok.env().obs_dim(), 6u);
  EXPECT_EQ(ok.env().action_dim(), 3u);
  EXPECT_EQ(ok.env().horizon(), 10u);
}

TEST_F(ReplayServerTest, ACheckpointOfAnotherSpecIsRefusedAtStartNamingBoth) {
  StartServer();
  auto actor = Actor();
  Fill(*actor, 1, 2, 3);
  ASSERT_TRUE(server_->Stop().ok());
  server_.reset();
  proto::EnvSpec other = Spec();
  other.set_obs_dim(22);
  *config_.mutable_replay()->mutable_env_spec() = other;
  ReplayServerOptions options;
  options.context = &context_;
  auto server = ReplayServer::Create(config_, options);
  ASSERT_FALSE(server.ok());
  EXPECT_EQ(server.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(server.status().message().find("obs_dim 6"), std::string::npos)
      << server.status().ToString();
  EXPECT_NE(server.status().message().find("obs_dim 22"), std::string::npos)
      << server.status().ToString();
}

TEST_F(ReplayServerTest, OnlyLearnersSampleAndOnlyActorsInsert) {
  StartServer();
  auto actor = Actor();
  Fill(*actor, 1, 3, 4);
  actor->Send(SampleRequest(17, 2));
  proto::Message reply = actor->Next();
  ASSERT_TRUE(reply.has_error()) << reply.DebugString();
  EXPECT_EQ(reply.error().code(), "wrong_role");
  EXPECT_EQ(reply.error().request_id(), 17u);
  auto observer = NewClient();
  ASSERT_TRUE(
      observer->Hello(proto::OBSERVER, "probe", server_->config_fingerprint(), proto::EnvSpec())
          .accepted());
  observer->Send(Batch(1, 2));
  reply = observer->Next();
  ASSERT_TRUE(reply.has_error()) << reply.DebugString();
  EXPECT_EQ(reply.error().code(), "wrong_role");
  EXPECT_EQ(reply.error().sequence(), 1u);
  EXPECT_EQ(observer->Stats().rejected().at("wrong_role"), 2u);
  auto learner = Learner();
  learner->Send(SampleRequest(1, 2));
  EXPECT_TRUE(learner->Next().has_sample_batch());
}

TEST_F(ReplayServerTest, RefusalsAndStatsAreNotHeldBehindAnInsertTheRateLimiterHolds) {
  // min size 10, buffer 2: without samples, inserts stop at 12 items.
  StartServer();
  auto held = Actor("actor-0");
  Fill(*held, 1, 1, 8);
  held->Send(Batch(2, 8));  // stores 4 of 8, then waits for samples
  ASSERT_TRUE(WaitFor([&] { return server_->GetStats().size() == 12; }));
  auto other = Actor("actor-1");
  proto::Message bad = Batch(1, 2);
  bad.mutable_insert()->mutable_obs()->RemoveLast();
  other->Send(bad);
  proto::Message reply = other->Next();
  ASSERT_TRUE(reply.has_error()) << reply.DebugString();
  EXPECT_EQ(reply.error().code(), "bad_shape");
  EXPECT_EQ(reply.error().sequence(), 1u);
  EXPECT_EQ(other->Stats().size(), 12u);
  // All of that while the held insert is still waiting, unanswered.
  EXPECT_FALSE(held->socket().Receive(milliseconds(0)).has_value());
  auto learner = Learner();
  learner->Send(SampleRequest(1, 4));
  ASSERT_TRUE(learner->Next().has_sample_batch());
  const proto::Message ack = held->Next();
  ASSERT_TRUE(ack.has_insert_ack()) << ack.DebugString();
  EXPECT_EQ(ack.insert_ack().sequence(), 2u);
}

TEST_F(ReplayServerTest, AnActorsNewHelloWaitsUntilItsQueuedBatchesAreStored) {
  // min size 10, buffer 2: without samples, inserts stop at 12 items.
  StartServer();
  auto old = Actor("actor-0");
  Fill(*old, 1, 1, 8);
  old->Send(Batch(2, 8));  // stores 4 of 8, then waits for samples
  old->Send(Batch(3, 8));  // queued behind it
  ASSERT_TRUE(WaitFor([&] { return server_->GetStats().size() == 12; }));
  // The actor restarts (a new connection) while its batches 2 and 3 are still in the
  // replay: its hello must not say "1", or it would number new data 2 and 3 and see it
  // dropped as duplicates of its predecessor's.
  auto restarted = NewClient();
  restarted->Send(net::MakeHello(proto::ACTOR, "actor-0", Spec(), server_->config_fingerprint()));
  EXPECT_FALSE(restarted->socket().Receive(milliseconds(300)).has_value())
      << "answered before batches 2, 3";
  // Other clients are not held up meanwhile.
  auto other = NewClient();
  EXPECT_TRUE(other->Hello(proto::ACTOR, "actor-1", server_->config_fingerprint()).accepted());
  auto learner = Learner();
  learner->Send(SampleRequest(1, 14));  // lets the 12 remaining items of batches 2 and 3 in
  ASSERT_TRUE(learner->Next().has_sample_batch());
  proto::Message reply = restarted->Next();
  ASSERT_TRUE(reply.has_hello_reply()) << reply.DebugString();
  EXPECT_TRUE(reply.hello_reply().accepted());
  EXPECT_EQ(reply.hello_reply().last_sequence(), 3u);
}

TEST_F(ReplayServerTest, AClientBeyondItsCreditsIsRefusedNamingTheBatch) {
  StartServer();  // credits 8; inserts stop at 12 items without samples
  auto actor = Actor();
  Fill(*actor, 1, 1, 8);
  // The replay allows twice the window (slack for acks of an earlier handshake): 16.
  for (uint64_t s = 2; s <= 17; ++s) actor->Send(Batch(s, 8));
  actor->Send(Batch(18, 8));  // one too many
  proto::Message reply = actor->Next();
  ASSERT_TRUE(reply.has_error()) << reply.DebugString();
  EXPECT_EQ(reply.error().code(), "over_credit");
  EXPECT_EQ(reply.error().sequence(), 18u);
  EXPECT_TRUE(net::IsTransientErrorCode(reply.error().code()));
  EXPECT_EQ(actor->Stats().rejected().at("over_credit"), 1u);
}

TEST_F(ReplayServerTest, QueuedBytesStayWithinTheBudgetAndComeBackAfterTheBurst) {
  max_queued_bytes_ = 1 << 20;
  config_.mutable_replay()->set_credits(1000);
  StartServer();
  auto actor = Actor();
  Fill(*actor, 1, 1, 12);  // the limiter now holds every insert
  // ~100 KB batches, 40 of them: 4 MB, four times the budget.
  constexpr uint32_t kPerBatch = 1300;
  for (uint64_t s = 2; s <= 41; ++s) actor->Send(Batch(s, kPerBatch));
  // The replay answers one connection's messages in order, refusals at once: the stats it
  // returns after the 40th batch count every refusal sent before them, however slow the machine.
  proto::Message stats_request;
  stats_request.mutable_stats_request();
  actor->Send(stats_request);
  int over_budget = 0;
  proto::Message reply = actor->Next();
  for (; reply.has_error() && over_budget <= 40; reply = actor->Next()) {
    EXPECT_EQ(reply.error().code(), "over_budget");
    EXPECT_GE(reply.error().sequence(), 2u);
    ++over_budget;
  }
  ASSERT_TRUE(reply.has_stats()) << reply.DebugString();
  const proto::Stats& stats = reply.stats();
  EXPECT_GE(over_budget, 25);  // at most ~10 fit in 1 MiB
  EXPECT_EQ(stats.rejected().at("over_budget"), static_cast<uint64_t>(over_budget));
  EXPECT_LE(stats.peak_queued_bytes(), stats.max_queued_bytes());
  EXPECT_EQ(stats.max_queued_bytes(), 1u << 20);
  EXPECT_GT(stats.queued_bytes(), 0u);
  // Once the learner lets the queued batches in, the bytes come back. The rate limiter lets
  // an item in while inserts * spi - samples <= spi * min_size_to_sample + error_buffer (12
  // here), so the last one goes in once expected - 12 items are drawn. The learner stops
  // there: drawing on could wait for inserts that never come (the server's insert count,
  // bumped after a whole batch, may lag the table and is no stopping rule).
  const proto::ReplayServiceConfig& limiter = config_.replay();
  ASSERT_EQ(limiter.samples_per_insert(), 1.0);  // so items drawn and inserted compare 1:1
  const auto max_lead =
      static_cast<uint64_t>(limiter.min_size_to_sample() + limiter.error_buffer());
  const uint64_t expected = 12 + static_cast<uint64_t>(40 - over_budget) * kPerBatch;
  auto learner = Learner();
  uint64_t drawn = 0;
  for (uint64_t id = 1; drawn + max_lead < expected; ++id) {
    learner->Send(SampleRequest(id, 2));
    const proto::Message sampled = learner->Next();
    ASSERT_TRUE(sampled.has_sample_batch())
        << "request " << id << ", " << drawn << " drawn; " << server_->GetStats().DebugString();
    drawn += sampled.sample_batch().count();
  }
  EXPECT_TRUE(WaitFor([&] { return server_->GetStats().inserted_transitions() == expected; }))
      << server_->GetStats().inserted_transitions() << " of " << expected << " inserted";
  EXPECT_TRUE(WaitFor([&] { return server_->GetStats().queued_bytes() == 0; }))
      << server_->GetStats().queued_bytes() << " bytes still queued";
}

TEST_F(ReplayServerTest, UnderCurveAKeyTakesOnlyTheRolesItsAllowListEntryGrants) {
  const std::string keys = dir_->File("keys");
  auto server_keys = net::GenerateCurveKeyPair(), actor_keys = net::GenerateCurveKeyPair();
  ASSERT_TRUE(server_keys.ok() && actor_keys.ok());
  std::filesystem::create_directories(keys + "/clients");
  ASSERT_TRUE(net::WriteCurveKeyFiles(keys, "server", *server_keys).ok());
  ASSERT_TRUE(net::WriteCurveKeyFiles(keys + "/clients", "actor-0", *actor_keys).ok());
  ASSERT_TRUE(io::WriteFileAtomically(keys + "/clients/actor-0.roles", "actor").ok());
  config_.mutable_security()->set_server_key(keys + "/server.key");
  config_.mutable_security()->set_authorized_clients(keys + "/clients");
  ReplayServerOptions options;
  options.context = &context_;
  options.bind = "tcp://127.0.0.1:*";
  auto server = ReplayServer::Create(config_, options);
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  auto endpoint = (*server)->Start();
  ASSERT_TRUE(endpoint.ok()) << endpoint.status().ToString();
  net::SocketOptions curve;
  curve.curve_server_key = server_keys->public_key;
  curve.curve_public_key = actor_keys->public_key;
  curve.curve_secret_key = actor_keys->secret_key;
  auto connect = [&] {
    auto socket = std::make_unique<net::Socket>(zmq::socket_type::dealer, curve, &context_);
    EXPECT_TRUE(socket->Connect(*endpoint).ok());
    return socket;
  };
  auto hello = [&](net::Socket& socket, proto::Role role, const std::string& id) {
    EXPECT_TRUE(
        socket.Send(net::MakeHello(role, id, Spec(), (*server)->config_fingerprint())).ok());
    std::optional<net::Received> r = socket.Receive(kReplyTimeout);
    EXPECT_TRUE(r && r->message.has_hello_reply());
    return r ? r->message.hello_reply() : proto::HelloReply();
  };
  auto as_learner = connect();
  const proto::HelloReply refused = hello(*as_learner, proto::LEARNER, "learner");
  EXPECT_FALSE(refused.accepted());
  EXPECT_NE(refused.reason().find("may take the roles [actor], not learner"), std::string::npos)
      << refused.reason();
  auto as_actor = connect();
  EXPECT_TRUE(hello(*as_actor, proto::ACTOR, "actor-0").accepted());
  ASSERT_TRUE((*server)->Stop().ok());
}

}  // namespace
}  // namespace spirl::replay
