// Garbage against running servers: random bytes, extra frames, empty and oversized messages,
// an old protocol version, a wrong spec, wrong dimensions, NaNs and a flood from one client.
// The replay and learner stay up, keep serving a well-behaved actor, and the replay's
// counters show every rejection by reason.

#include <gtest/gtest.h>

#include <random>

#include "env_spec/maze_env_config.h"
#include "envs/env_factory.h"
#include "learner/sac/agent_factory.h"
#include "tests/integration/service_cluster.h"

namespace spirl::integration {
namespace {

class GarbageTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto dir = io::TempDirectory::Create("spirl_garbage_");
    ASSERT_TRUE(dir.ok());
    dir_ = new io::TempDirectory(std::move(dir).value());
    MakeSkillModel(*dir_);
  }
  static void TearDownTestSuite() { delete dir_; }
  static io::TempDirectory* dir_;
};
io::TempDirectory* GarbageTest::dir_ = nullptr;

// The EnvSpec and fingerprint a real actor of `config` announces.
std::pair<proto::EnvSpec, std::string> ActorIdentity(proto::ServiceConfig config) {
  EXPECT_TRUE(config::ValidateServiceConfig(&config).ok());
  auto env = envs::MakeMazeEnv(config.train().env());
  EXPECT_TRUE(env.ok());
  auto models = learner::LoadPretrainedModels(config.train());
  EXPECT_TRUE(models.ok());
  const int nz = static_cast<int>(models->skill.model->config().latent_dim());
  return {learner::MakeEnvSpec(config.train(), *models, (*env)->observation_spec(), nz),
          config::ConfigFingerprint(config)};
}

TEST_F(GarbageTest, ServersSurviveGarbageKeepServingAndCountEveryRejection) {
  proto::ServiceConfig c = SmallServiceConfig(dir_->File("run"), dir_->File("skills"));
  c.mutable_replay()->set_max_message_bytes(1 << 20);
  const std::string config = dir_->File("garbage.pbtxt");
  WriteConfig(config, c);
  RunningDaemon replay = StartDaemon({"replay", config, "--bind", "tcp://127.0.0.1:*"},
                                     dir_->File("replay.log"), dir_->File("replay.endpoints"));
  const std::string r = replay.endpoints.replay();
  RunningDaemon learner = StartDaemon({"learner", config, "--replay", r, "--params-bind",
                                       "tcp://127.0.0.1:*", "--snapshot-bind", "tcp://127.0.0.1:*"},
                                      dir_->File("learner.log"), dir_->File("learner.endpoints"));
  RunningDaemon actor =
      StartDaemon({"actor", config, "--id", "0", "--replay", r, "--params",
                   learner.endpoints.params(), "--snapshot", learner.endpoints.snapshot()},
                  dir_->File("actor.log"));
  StatsClient stats(r);
  ASSERT_TRUE(WaitUntil(
      [&] {
        auto s = stats.Get();
        return s && s->inserted_transitions() > 100;
      },
      milliseconds(120000)));

  const auto identity = ActorIdentity(c);
  const auto& spec = identity.first;
  const auto& fingerprint = identity.second;
  std::mt19937 rng(7);
  auto random_bytes = [&](size_t n) {
    std::string s(n, '\0');
    for (char& ch : s) ch = static_cast<char>(rng());
    return s;
  };
  net::Socket bad(zmq::socket_type::dealer, net::SocketOptions{.identity = "garbage"});
  ASSERT_TRUE(bad.Connect(r).ok());
  // Random bytes, a flood of them, extra frames, an empty message.
  int sent = 0;
  for (int i = 0; i < 2000; ++i)
    sent += bad.SendBytes(random_bytes(1 + rng() % 300), {}, false).ok();
  bad.raw().send(zmq::str_buffer("a"), zmq::send_flags::sndmore);
  bad.raw().send(zmq::str_buffer("b"), zmq::send_flags::none);
  ASSERT_TRUE(bad.SendBytes("", {}, false).ok());
  // An old protocol version, and a hello with another spec.
  proto::Message old = net::MakeHello(proto::ACTOR, "garbage", spec, fingerprint);
  old.mutable_hello()->set_protocol_version(0);
  ASSERT_TRUE(bad.Send(old, {}, false).ok());
  proto::EnvSpec other = spec;
  other.set_obs_dim(spec.obs_dim() + 1);
  ASSERT_TRUE(
      bad.Send(net::MakeHello(proto::ACTOR, "garbage", other, fingerprint), {}, false).ok());
  // An accepted hello, then a batch with wrong dimensions and one with a NaN.
  ASSERT_TRUE(bad.Send(net::MakeHello(proto::ACTOR, "garbage", spec, fingerprint), {}, false).ok());
  auto batch = [&](uint32_t count, int obs_floats, float value) {
    proto::Message m;
    proto::InsertBatch* b = m.mutable_insert();
    b->set_client_id("garbage");
    b->set_sequence(1);
    b->set_count(count);
    for (int i = 0; i < obs_floats; ++i) b->add_obs(value), b->add_next_obs(0.0f);
    for (uint32_t i = 0; i < count * spec.action_dim(); ++i) b->add_action(0.0f);
    for (uint32_t i = 0; i < count; ++i) {
      b->add_reward(0.0f), b->add_done(0.0f), b->add_env_steps(10), b->add_policy_version(1);
    }
    return m;
  };
  ASSERT_TRUE(bad.Send(batch(2, static_cast<int>(2 * spec.obs_dim() - 1), 0.0f), {}, false).ok());
  ASSERT_TRUE(
      bad.Send(batch(2, static_cast<int>(2 * spec.obs_dim()), std::nanf("")), {}, false).ok());
  // Oversized: ZeroMQ drops it (and the connection) before the application sees it.
  net::Socket big(zmq::socket_type::dealer);
  ASSERT_TRUE(big.Connect(r).ok());
  ASSERT_TRUE(big.SendBytes(std::string(2 << 20, 'x'), {}, false).ok());
  // Garbage to the learner's snapshot socket too.
  net::Socket to_learner(zmq::socket_type::dealer);
  ASSERT_TRUE(to_learner.Connect(learner.endpoints.snapshot()).ok());
  for (int i = 0; i < 200; ++i) to_learner.SendBytes(random_bytes(1 + rng() % 100), {}, false);

  // Every rejection is counted by reason.
  proto::Stats s;
  ASSERT_TRUE(WaitUntil(
      [&] {
        auto got = stats.Get();
        if (got) s = *got;
        return got && s.rejected().count("malformed") && s.rejected().at("malformed") >= 1000 &&
               s.rejected().count("refused_hello") && s.rejected().at("refused_hello") >= 2 &&
               s.rejected().count("bad_shape") && s.rejected().count("not_finite");
      },
      milliseconds(60000)))
      << s.ShortDebugString();
  EXPECT_GT(sent, 1000);
  // Both servers are up and still serve: the actor's transitions keep arriving, and the
  // learner still answers snapshot requests.
  const uint64_t before = s.inserted_transitions();
  EXPECT_TRUE(WaitUntil(
      [&] {
        auto x = stats.Get();
        return x && x->inserted_transitions() > before + 100;
      },
      milliseconds(60000)));
  EXPECT_FALSE(replay.process->Poll().has_value());
  EXPECT_FALSE(learner.process->Poll().has_value());
  EXPECT_TRUE(CurrentSnapshot(learner.endpoints.snapshot()).has_value());

  actor.process->Stop(milliseconds(20000));
  EXPECT_TRUE(learner.process->Stop(milliseconds(20000)).ok());
  EXPECT_TRUE(replay.process->Stop(milliseconds(20000)).ok());
}

}  // namespace
}  // namespace spirl::integration
