// ParameterPublisher over real sockets: the snapshot ROUTER serves the current version on
// request (before any update too), the PUB socket carries increasing versions and a
// conflating subscriber ends on the newest; bad requests are answered and serving goes on.

#include "learner/service/parameter_publisher.h"

#include <gtest/gtest.h>

#include <atomic>

#include "common/config/config_errors.h"
#include "common/config/train_config.h"
#include "common/io/tensor_io.h"
#include "common/nn/parameter_io.h"
#include "tests/learner/service/test_support.h"

namespace spirl::learner {
namespace {

using testing::WaitUntil;

std::string UniqueInproc(const std::string& name) {
  static std::atomic<int> counter{0};
  return "inproc://publisher-test-" + name + "-" + std::to_string(counter.fetch_add(1));
}

std::unique_ptr<model::PolicyNet> SmallPolicy(uint64_t seed) {
  ObsSpec spec;
  spec.Add("position", 2);
  proto::SacAgentConfig c;
  c.set_method(proto::FLAT_SAC);
  c.add_flat_policy_hidden(8);
  config::ConfigErrors errors;
  config::ResolveSacAgentConfig(&c, errors);
  nn::Rng rng(seed);
  auto policy = model::PolicyNet::Create(c, spec, 2, nullptr, &rng);
  EXPECT_TRUE(policy.ok()) << policy.status().ToString();
  return std::move(policy).value();
}

std::unique_ptr<ParameterPublisher> Bound() {
  auto p = ParameterPublisher::Bind(
      {.params_bind = UniqueInproc("pub"), .snapshot_bind = UniqueInproc("snap")});
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  return std::move(p).value();
}

// Sends `request` and serves until the reply arrives.
std::optional<proto::Message> Ask(ParameterPublisher& publisher, net::Socket& dealer,
                                  const proto::Message& request) {
  EXPECT_TRUE(dealer.Send(request).ok());
  std::optional<proto::Message> reply;
  WaitUntil([&] {
    publisher.ServeRequests();
    if (auto r = dealer.Receive(std::chrono::milliseconds(1)); r && r->status.ok())
      reply = r->message;
    return reply.has_value();
  });
  return reply;
}

proto::Message SnapshotRequest(uint64_t have) {
  proto::Message m;
  m.mutable_snapshot_request()->set_have_version(have);
  return m;
}

TEST(ParameterPublisherTest, ServesVersionOneOnRequestBeforeAnyUpdate) {
  auto publisher = Bound();
  auto policy = SmallPolicy(1);
  ASSERT_TRUE(publisher->Publish(1, 0, 0, *policy).ok());
  net::Socket dealer(zmq::socket_type::dealer);
  ASSERT_TRUE(dealer.Connect(publisher->snapshot_endpoint()).ok());
  auto reply = Ask(*publisher, dealer, SnapshotRequest(0));
  ASSERT_TRUE(reply && reply->has_snapshot());
  EXPECT_EQ(reply->snapshot().version(), 1u);
  EXPECT_EQ(reply->snapshot().updates(), 0u);
  // The tensors rebuild the same policy in an actor's differently initialised copy.
  auto actor_copy = SmallPolicy(99);
  ASSERT_TRUE(
      io::UnpackTensors(reply->snapshot().policy(), nn::ValuesAsNamedTensors(actor_copy->State()))
          .ok());
  nn::ParameterList a = policy->State(), b = actor_copy->State();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i]->value, b[i]->value) << a[i]->name;
  // Nothing newer than what the requester has: the header only.
  auto same = Ask(*publisher, dealer, SnapshotRequest(1));
  ASSERT_TRUE(same && same->has_snapshot());
  EXPECT_EQ(same->snapshot().version(), 1u);
  EXPECT_EQ(same->snapshot().policy().tensors_size(), 0);
  EXPECT_EQ(publisher->stats().requests_served, 2u);
}

TEST(ParameterPublisherTest, VersionsMustStrictlyIncrease) {
  auto publisher = Bound();
  auto policy = SmallPolicy(1);
  ASSERT_TRUE(publisher->Publish(3, 0, 0, *policy).ok());
  EXPECT_EQ(publisher->Publish(3, 1, 0, *policy).code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(publisher->Publish(2, 1, 0, *policy).code(), StatusCode::kFailedPrecondition);
  EXPECT_TRUE(publisher->Publish(4, 1, 0, *policy).ok());
  EXPECT_EQ(publisher->version(), 4u);
}

TEST(ParameterPublisherTest, AConflatingSubscriberSeesIncreasingVersionsAndEndsOnTheLatest) {
  auto publisher = Bound();
  auto policy = SmallPolicy(1);
  net::SocketOptions options;
  options.conflate = true;
  net::Socket sub(zmq::socket_type::sub, options);
  sub.SubscribeAll();
  ASSERT_TRUE(sub.Connect(publisher->params_endpoint()).ok());
  uint64_t version = 0, last_seen = 0;
  // PUB drops what is sent before the subscription lands: publish until one arrives.
  ASSERT_TRUE(WaitUntil([&] {
    ++version;
    EXPECT_TRUE(publisher->Publish(version, version, 0, *policy).ok());
    if (auto r = sub.Receive(std::chrono::milliseconds(1)); r && r->status.ok())
      last_seen = r->message.snapshot().version();
    return last_seen > 0;
  }));
  for (int i = 0; i < 20; ++i) {
    ++version;
    ASSERT_TRUE(publisher->Publish(version, version, 0, *policy).ok());
  }
  ASSERT_TRUE(WaitUntil([&] {
    if (auto r = sub.Receive(std::chrono::milliseconds(1)); r && r->status.ok()) {
      const proto::ParameterSnapshot& s = r->message.snapshot();
      EXPECT_GT(s.version(), last_seen);  // never backwards
      EXPECT_GT(s.policy().tensors_size(), 0);
      last_seen = s.version();
    }
    return last_seen == version;
  }));
}

TEST(ParameterPublisherTest, AMalformedRequestIsAnsweredWithAnErrorAndServingGoesOn) {
  auto publisher = Bound();
  auto policy = SmallPolicy(1);
  net::Socket dealer(zmq::socket_type::dealer);
  ASSERT_TRUE(dealer.Connect(publisher->snapshot_endpoint()).ok());
  auto early = Ask(*publisher, dealer, SnapshotRequest(0));
  ASSERT_TRUE(early && early->has_error());  // nothing published yet
  ASSERT_TRUE(publisher->Publish(1, 0, 0, *policy).ok());
  proto::Message stats;
  stats.mutable_stats_request();
  auto error = Ask(*publisher, dealer, stats);
  ASSERT_TRUE(error && error->has_error());
  EXPECT_NE(error->error().reason().find("expected snapshot_request"), std::string::npos)
      << error->error().reason();
  ASSERT_TRUE(dealer.SendBytes("\xff\xff garbage").ok());
  auto snapshot = Ask(*publisher, dealer, SnapshotRequest(0));
  // The garbage got its own error first; skip it.
  if (snapshot && snapshot->has_error()) {
    snapshot.reset();
    WaitUntil([&] {
      publisher->ServeRequests();
      if (auto r = dealer.Receive(std::chrono::milliseconds(1)); r && r->status.ok())
        snapshot = r->message;
      return snapshot.has_value();
    });
  }
  ASSERT_TRUE(snapshot && snapshot->has_snapshot());
  EXPECT_EQ(snapshot->snapshot().version(), 1u);
  EXPECT_EQ(publisher->stats().bad_requests, 2u);
}

}  // namespace
}  // namespace spirl::learner
