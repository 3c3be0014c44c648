// CURVE end to end with real daemons: with security configured, an actor holding an
// authorized key trains through the replay and learner; an actor with an unknown key and a
// client with no keys get nothing through, and the replay logs the refusals.

#include <gtest/gtest.h>

#include <filesystem>

#include "common/io/atomic_file.h"
#include "common/net/curve_keys.h"
#include "tests/integration/service_cluster.h"

namespace spirl::integration {
namespace {

class SecurityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto dir = io::TempDirectory::Create("spirl_security_");
    ASSERT_TRUE(dir.ok());
    dir_ = new io::TempDirectory(std::move(dir).value());
    MakeSkillModel(*dir_);
  }
  static void TearDownTestSuite() { delete dir_; }

  static net::CurveKeyPair MakeKey(const std::string& dir, const std::string& name) {
    auto keys = net::GenerateCurveKeyPair();
    EXPECT_TRUE(keys.ok());
    std::filesystem::create_directories(dir);
    EXPECT_TRUE(net::WriteCurveKeyFiles(dir, name, *keys).ok());
    return *keys;
  }

  static io::TempDirectory* dir_;
};
io::TempDirectory* SecurityTest::dir_ = nullptr;

TEST_F(SecurityTest, OnlyAuthorizedClientsGetThrough) {
  const std::string keys = dir_->File("keys"), clients = dir_->File("keys/clients");
  const net::CurveKeyPair server = MakeKey(keys, "server");
  const net::CurveKeyPair client = MakeKey(keys, "client");
  MakeKey(keys, "intruder");
  std::filesystem::create_directories(clients);
  std::filesystem::copy_file(keys + "/client.pub", clients + "/client.pub");

  proto::ServiceConfig c = SmallServiceConfig(dir_->File("run"), dir_->File("skills"));
  c.mutable_security()->set_server_key(keys + "/server.key");
  c.mutable_security()->set_authorized_clients(clients);
  c.mutable_security()->set_client_key(keys + "/client.key");
  c.mutable_security()->set_server_public_key(keys + "/server.pub");
  const std::string config = dir_->File("secure.pbtxt");
  WriteConfig(config, c);
  proto::ServiceConfig intruder_config = c;
  intruder_config.mutable_security()->set_client_key(keys + "/intruder.key");
  const std::string intruder = dir_->File("intruder.pbtxt");
  WriteConfig(intruder, intruder_config);

  RunningDaemon replay = StartDaemon({"replay", config, "--bind", "tcp://127.0.0.1:*"},
                                     dir_->File("replay.log"), dir_->File("replay.endpoints"));
  const std::string r = replay.endpoints.replay();
  RunningDaemon learner = StartDaemon({"learner", config, "--replay", r, "--params-bind",
                                       "tcp://127.0.0.1:*", "--snapshot-bind", "tcp://127.0.0.1:*"},
                                      dir_->File("learner.log"), dir_->File("learner.endpoints"));
  const proto::Endpoints& l = learner.endpoints;
  RunningDaemon actor = StartDaemon({"actor", config, "--id", "0", "--replay", r, "--params",
                                     l.params(), "--snapshot", l.snapshot()},
                                    dir_->File("actor.log"));
  RunningDaemon bad = StartDaemon({"actor", intruder, "--id", "9", "--replay", r, "--params",
                                   l.params(), "--snapshot", l.snapshot()},
                                  dir_->File("intruder.log"));

  // An observer with the authorized key sees the actor's transitions and the learner's updates.
  net::SocketOptions curve;
  curve.curve_server_key = server.public_key;
  curve.curve_public_key = client.public_key;
  curve.curve_secret_key = client.secret_key;
  auto stats = [&](const net::SocketOptions& options) -> std::optional<proto::Stats> {
    net::Socket s(zmq::socket_type::dealer, options);
    EXPECT_TRUE(s.Connect(r).ok());
    proto::Message m;
    m.mutable_stats_request();
    if (!s.Send(m).ok()) return std::nullopt;
    auto reply = s.Receive(milliseconds(1000));
    if (!reply || !reply->message.has_stats()) return std::nullopt;
    return reply->message.stats();
  };
  proto::Stats last;
  ASSERT_TRUE(WaitUntil(
      [&] {
        auto s = stats(curve);
        if (s) last = *s;
        return s && s->inserted_transitions() > 300 && s->sampled_transitions() > 0 &&
               s->newest_policy_version() >= 2;
      },
      milliseconds(120000)))
      << last.ShortDebugString();
  // Only the learner and actor-0 ever completed a handshake; the intruder's hello never arrived.
  EXPECT_EQ(last.clients(), 2u) << last.ShortDebugString();
  // A client without keys gets no answer at all.
  EXPECT_FALSE(stats(net::SocketOptions{}).has_value());
  // The intruder is still trying (not crashed, not served), and the replay logged refusals.
  EXPECT_FALSE(bad.process->Poll().has_value());
  auto replay_log = io::ReadFile(dir_->File("replay.log"));
  ASSERT_TRUE(replay_log.ok());
  EXPECT_NE(replay_log->find("is not authorized"), std::string::npos);

  bad.process->Stop(milliseconds(20000));
  actor.process->Stop(milliseconds(20000));
  learner.process->Stop(milliseconds(20000));
  EXPECT_TRUE(replay.process->Stop(milliseconds(20000)).ok());
}

TEST_F(SecurityTest, BindingBeyondLoopbackWithoutCurveIsRefused) {
  proto::ServiceConfig c = SmallServiceConfig(dir_->File("open"), dir_->File("skills"));
  const std::string config = dir_->File("open.pbtxt");
  WriteConfig(config, c);
  auto run = process::ChildProcess::Start(
      {SPIRL_BINARY, "replay", config, "--bind", "tcp://0.0.0.0:*"}, dir_->File("open.log"));
  ASSERT_TRUE(run.ok());
  auto exit = run->Wait(milliseconds(30000));
  ASSERT_TRUE(exit.has_value());
  EXPECT_FALSE(exit->ok());
  auto log = io::ReadFile(dir_->File("open.log"));
  ASSERT_TRUE(log.ok());
  EXPECT_NE(log->find("--insecure"), std::string::npos) << *log;
}

}  // namespace
}  // namespace spirl::integration
