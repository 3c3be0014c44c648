// ReplaySampler against a fake replay ROUTER over real sockets: the handshake, prefetching,
// decoding to features x batch matrices, refusals, bad replies, and recovery from a restart.

#include "learner/service/replay_sampler.h"

#include <gtest/gtest.h>

#include <atomic>

#include "common/net/protocol.h"
#include "tests/learner/service/test_support.h"

namespace spirl::learner {
namespace {

using Clock = std::chrono::steady_clock;
using testing::FakeReplay;
using testing::FakeReplayOptions;
using testing::WaitUntil;

std::string UniqueInproc(const std::string& name) {
  static std::atomic<int> counter{0};
  return "inproc://sampler-test-" + name + "-" + std::to_string(counter.fetch_add(1));
}

ReplaySamplerOptions Options(const std::string& endpoint, uint32_t prefetch = 3) {
  ReplaySamplerOptions o;
  o.endpoint = endpoint;
  o.env.set_obs_dim(5);
  o.env.set_action_dim(2);
  o.env.set_horizon(3);
  o.config_fingerprint = "0123456789abcdef";
  o.batch_size = 4;
  o.prefetch = prefetch;
  return o;
}

StatusOr<SampledBatch> NextWithin(ReplaySampler& s,
                                  std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
  return s.Next(Clock::now() + timeout, 7);
}

TEST(ReplaySamplerTest, SendsALearnerHelloWithTheSpecAndFingerprint) {
  FakeReplay fake({.bind = UniqueInproc("hello")});
  auto sampler = ReplaySampler::Connect(Options(fake.endpoint()));
  ASSERT_TRUE(sampler.ok()) << sampler.status().ToString();
  ASSERT_TRUE(NextWithin(**sampler).ok());
  const proto::Hello hello = fake.last_hello();
  EXPECT_EQ(hello.role(), proto::LEARNER);
  EXPECT_EQ(hello.client_id(), "learner");
  EXPECT_EQ(hello.protocol_version(), net::kProtocolVersion);
  EXPECT_EQ(hello.env().obs_dim(), 5u);
  EXPECT_EQ(hello.env().action_dim(), 2u);
  EXPECT_EQ(hello.config_fingerprint(), "0123456789abcdef");
  EXPECT_TRUE((*sampler)->handshaken());
  EXPECT_EQ((*sampler)->server_instance(), "fake-1");
}

TEST(ReplaySamplerTest, KeepsPrefetchRequestsInFlightAndReplacesEachAnsweredOne) {
  FakeReplay fake({.bind = UniqueInproc("prefetch"), .hold = true});
  auto sampler = ReplaySampler::Connect(Options(fake.endpoint(), /*prefetch=*/3));
  ASSERT_TRUE(sampler.ok());
  // Nothing is answered yet: Next times out, but the pipeline fills.
  ASSERT_TRUE(WaitUntil([&] {
    auto r = (*sampler)->Next(Clock::now() + std::chrono::milliseconds(5));
    EXPECT_FALSE(r.ok());
    return fake.requests() >= 3;
  }));
  for (int i = 0; i < 20; ++i)
    EXPECT_FALSE((*sampler)->Next(Clock::now() + std::chrono::milliseconds(1)).ok());
  EXPECT_EQ(fake.requests(), 3);  // never more than prefetch
  EXPECT_EQ((*sampler)->outstanding(), 3u);
  fake.Release(1);
  auto batch = NextWithin(**sampler);
  ASSERT_TRUE(batch.ok()) << batch.status().ToString();
  EXPECT_EQ(batch->request_id, 1u);
  EXPECT_TRUE(WaitUntil([&] { return fake.requests() == 4; }));  // the answered one was replaced
  EXPECT_EQ((*sampler)->outstanding(), 3u);
  fake.Release(2);
  EXPECT_EQ(NextWithin(**sampler)->request_id, 2u);  // in request order
  EXPECT_EQ(NextWithin(**sampler)->request_id, 3u);
}

TEST(ReplaySamplerTest, DecodesTransitionMajorArraysIntoFeatureByBatchMatrices) {
  FakeReplay fake({.bind = UniqueInproc("decode"), .first_batch = 5});
  ReplaySamplerOptions o = Options(fake.endpoint());
  auto sampler = ReplaySampler::Connect(o);
  ASSERT_TRUE(sampler.ok());
  auto got = NextWithin(**sampler);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  const proto::SampleBatch sent = testing::SyntheticBatch(5, 4, o.env, 10);
  const replay::TransitionBatch& b = got->batch;
  ASSERT_EQ(b.obs.rows(), 5);
  ASSERT_EQ(b.obs.cols(), 4);
  ASSERT_EQ(b.action.rows(), 2);
  ASSERT_EQ(b.reward.rows(), 1);
  ASSERT_EQ(b.next_obs.cols(), 4);
  ASSERT_EQ(b.done.cols(), 4);
  for (int j = 0; j < 4; ++j) {
    for (int f = 0; f < 5; ++f) {
      EXPECT_EQ(b.obs(f, j), sent.obs(j * 5 + f));
      EXPECT_EQ(b.next_obs(f, j), sent.next_obs(j * 5 + f));
    }
    for (int f = 0; f < 2; ++f) EXPECT_EQ(b.action(f, j), sent.action(j * 2 + f));
    EXPECT_EQ(b.reward(0, j), sent.reward(j));
    EXPECT_EQ(b.done(0, j), sent.done(j));
  }
  EXPECT_EQ(got->policy_version, std::vector<uint64_t>(4, 1));
  EXPECT_EQ(got->inserted_env_steps, 60u);
  EXPECT_EQ(got->table_size, 105u);
  EXPECT_EQ(got->inserted_transitions, 24u);
}

TEST(ReplaySamplerTest, ARefusedHelloIsAnErrorWithTheReplaysReason) {
  FakeReplay fake({.bind = UniqueInproc("refuse"), .refuse_reason = "config fingerprint differs"});
  auto sampler = ReplaySampler::Connect(Options(fake.endpoint()));
  ASSERT_TRUE(sampler.ok());
  auto r = NextWithin(**sampler);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("config fingerprint differs"), std::string::npos)
      << r.status().ToString();
  auto again = (*sampler)->Next(Clock::now());
  EXPECT_EQ(again.status().code(), StatusCode::kFailedPrecondition);  // sticky: do not retry
  EXPECT_EQ(fake.requests(), 0);
}

void ExpectBadReplyNaming(const std::function<void(proto::SampleBatch*)>& corrupt,
                          const std::string& words) {
  SCOPED_TRACE(words);
  FakeReplay fake({.bind = UniqueInproc("bad"), .corrupt = [&](uint64_t i, proto::SampleBatch* b) {
                     if (i == 0) corrupt(b);
                   }});
  auto sampler = ReplaySampler::Connect(Options(fake.endpoint()));
  ASSERT_TRUE(sampler.ok());
  auto bad = NextWithin(**sampler);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find(words), std::string::npos) << bad.status().ToString();
  EXPECT_EQ((*sampler)->stats().bad_replies, 1u);
  // The request was replaced: the next good batch arrives.
  auto good = NextWithin(**sampler);
  EXPECT_TRUE(good.ok()) << good.status().ToString();
}

TEST(ReplaySamplerTest, AMisShapedOrNonFiniteBatchIsAnErrorNamingTheFieldAndSamplingGoesOn) {
  ExpectBadReplyNaming([](proto::SampleBatch* b) { b->mutable_obs()->RemoveLast(); },
                       "field obs holds 19 floats");
  ExpectBadReplyNaming([](proto::SampleBatch* b) { b->add_action(0.5f); }, "field action");
  ExpectBadReplyNaming([](proto::SampleBatch* b) { b->set_reward(2, NAN); },
                       "field reward has a non-finite value at item 2");
  ExpectBadReplyNaming([](proto::SampleBatch* b) { b->set_next_obs(0, INFINITY); },
                       "field next_obs has a non-finite");
  ExpectBadReplyNaming([](proto::SampleBatch* b) { b->mutable_done()->RemoveLast(); },
                       "field done");
  ExpectBadReplyNaming([](proto::SampleBatch* b) { b->clear_policy_version(); }, "policy_version");
  ExpectBadReplyNaming([](proto::SampleBatch* b) { b->set_count(3); }, "count 3, requested 4");
  ExpectBadReplyNaming(
      [](proto::SampleBatch* b) {
        for (int j = 0; j < 3; ++j) b->add_discount(0.9f);
      },
      "field discount holds 3 floats");
  ExpectBadReplyNaming(
      [](proto::SampleBatch* b) {
        for (float d : {0.9f, 0.0f, 0.9f, 0.9f}) b->add_discount(d);
      },
      "discount has 0.000000 at item 1");
}

TEST(ReplaySamplerTest, NStepDiscountsReachTheBatchAndAOneStepBatchHasNone) {
  FakeReplay fake(
      {.bind = UniqueInproc("discount"), .corrupt = [](uint64_t i, proto::SampleBatch* b) {
         if (i == 0) {
           for (float d : {0.9f, 0.81f, 0.729f, 1.0f}) b->add_discount(d);
         }
       }});
  auto sampler = ReplaySampler::Connect(Options(fake.endpoint()));
  ASSERT_TRUE(sampler.ok());
  auto first = NextWithin(**sampler);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  ASSERT_EQ(first->batch.discount.rows(), 1);
  ASSERT_EQ(first->batch.discount.cols(), 4);
  EXPECT_EQ(first->batch.discount(0, 0), 0.9f);
  EXPECT_EQ(first->batch.discount(0, 2), 0.729f);
  EXPECT_EQ(first->batch.discount(0, 3), 1.0f);
  auto second = NextWithin(**sampler);
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_EQ(second->batch.discount.size(), 0);  // the agent bootstraps with its gamma
}

TEST(ReplaySamplerTest, RedoesTheHandshakeAndResendsOutstandingRequestsAfterAReplayRestart) {
  std::string endpoint;
  ReplaySamplerOptions o;
  std::unique_ptr<ReplaySampler> sampler;
  {
    FakeReplay first({.bind = "tcp://127.0.0.1:*", .instance = "first"});
    endpoint = first.endpoint();
    o = Options(endpoint, 2);
    o.silence = std::chrono::milliseconds(200);
    o.hello_resend = std::chrono::milliseconds(100);
    auto s = ReplaySampler::Connect(o);
    ASSERT_TRUE(s.ok());
    sampler = std::move(s).value();
    ASSERT_TRUE(NextWithin(*sampler).ok());
    EXPECT_EQ(sampler->server_instance(), "first");
  }
  // A new replay on the same port; the old one took the outstanding requests with it.
  FakeReplay second({.bind = endpoint, .first_batch = 40, .instance = "second"});
  ASSERT_EQ(second.endpoint(), endpoint);
  const uint64_t handshakes = sampler->stats().handshakes;
  bool fresh = false;
  ASSERT_TRUE(WaitUntil([&] {
    auto b = sampler->Next(Clock::now() + std::chrono::milliseconds(20));
    fresh = b.ok() && b->table_size >= 140;  // a batch from the second replay
    return fresh;
  }));
  EXPECT_EQ(sampler->server_instance(), "second");
  EXPECT_GT(sampler->stats().handshakes, handshakes);
  EXPECT_GE(sampler->stats().reissues, 1u);
}

TEST(ReplaySamplerTest, AfterASilenceItResendsTheSameRequestsAndDropsTheDuplicateAnswers) {
  FakeReplay fake({.bind = UniqueInproc("silence"), .hold = true});
  ReplaySamplerOptions o = Options(fake.endpoint(), 2);
  o.silence = std::chrono::milliseconds(20);
  o.max_silence = std::chrono::milliseconds(40);
  auto sampler = ReplaySampler::Connect(o);
  ASSERT_TRUE(sampler.ok());
  // A replay that only waits (same instance): hello again, re-send ids 1 and 2.
  ASSERT_TRUE(WaitUntil([&] {
    (void)(*sampler)->Next(Clock::now() + std::chrono::milliseconds(5));
    return fake.hellos() >= 2 && fake.requests() >= 4;
  }));
  EXPECT_GE((*sampler)->stats().reissues, 1u);
  fake.Release(1000);  // answer every copy from now on
  std::vector<uint64_t> ids;
  for (int i = 0; i < 3; ++i) {
    auto b = NextWithin(**sampler);
    ASSERT_TRUE(b.ok()) << b.status().ToString();
    ids.push_back(b->request_id);
  }
  EXPECT_EQ(ids, (std::vector<uint64_t>{1, 2, 3}));  // each id once, in order
  EXPECT_GE((*sampler)->stats().stale_replies, 1u);
}

TEST(ReplaySamplerTest, ConnectRejectsAnEmptySpecOrBatchSize) {
  ReplaySamplerOptions o = Options("inproc://unused");
  o.batch_size = 0;
  EXPECT_EQ(ReplaySampler::Connect(o).status().code(), StatusCode::kInvalidArgument);
  o = Options("inproc://unused");
  o.env.set_obs_dim(0);
  EXPECT_EQ(ReplaySampler::Connect(o).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace spirl::learner
