// CURVE security: an authorized client talks to a CURVE server; an unknown key or a client
// without keys gets nothing through and is counted; key files round-trip; binding beyond
// this machine unencrypted is refused unless insecure.

#include <gtest/gtest.h>

#include <chrono>

#include "common/io/atomic_file.h"
#include "common/io/temp_dir.h"
#include "common/net/client_roles.h"
#include "common/net/curve_keys.h"
#include "common/net/socket.h"
#include "common/net/socket_security.h"
#include "common/net/zap_authenticator.h"

namespace spirl::net {
namespace {

using std::chrono::milliseconds;

proto::Message Ping(uint64_t id) {
  proto::Message m;
  m.mutable_snapshot_request()->set_have_version(id);
  return m;
}

class CurveTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto server = GenerateCurveKeyPair();
    auto good = GenerateCurveKeyPair();
    auto bad = GenerateCurveKeyPair();
    ASSERT_TRUE(server.ok() && good.ok() && bad.ok());
    server_keys_ = *server;
    good_ = *good;
    bad_ = *bad;
    auto auth = ZapAuthenticator::Start({good_.public_key}, &context_);
    ASSERT_TRUE(auth.ok()) << auth.status().ToString();
    auth_ = std::move(auth).value();
    SocketOptions o;
    o.curve_server = true;
    o.curve_secret_key = server_keys_.secret_key;
    server_ = std::make_unique<Socket>(zmq::socket_type::router, o, &context_);
    auto bound = server_->Bind("tcp://127.0.0.1:*");
    ASSERT_TRUE(bound.ok());
    endpoint_ = *bound;
  }

  std::unique_ptr<Socket> Client(const CurveKeyPair* keys) {
    SocketOptions o;
    if (keys != nullptr) {
      o.curve_server_key = server_keys_.public_key;
      o.curve_public_key = keys->public_key;
      o.curve_secret_key = keys->secret_key;
    }
    auto s = std::make_unique<Socket>(zmq::socket_type::dealer, o, &context_);
    EXPECT_TRUE(s->Connect(endpoint_).ok());
    return s;
  }

  zmq::context_t context_{1};
  CurveKeyPair server_keys_, good_, bad_;
  std::unique_ptr<ZapAuthenticator> auth_;
  std::unique_ptr<Socket> server_;
  std::string endpoint_;
};

TEST_F(CurveTest, AnAuthorizedClientIsServed) {
  auto client = Client(&good_);
  ASSERT_TRUE(client->Send(Ping(1), {}, /*dont_wait=*/false).ok());
  auto got = server_->Receive(milliseconds(5000));
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->message.snapshot_request().have_version(), 1u);
  ASSERT_TRUE(server_->Send(Ping(2), got->identity).ok());
  auto reply = client->Receive(milliseconds(5000));
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->message.snapshot_request().have_version(), 2u);
  EXPECT_GE(auth_->accepted(), 1);
}

TEST_F(CurveTest, AnAuthorizedClientsMessagesCarryItsKey) {
  auto client = Client(&good_);
  ASSERT_TRUE(client->Send(Ping(1), {}, /*dont_wait=*/false).ok());
  auto got = server_->Receive(milliseconds(5000));
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->user_id, good_.public_key);  // what the replay checks roles against
}

TEST_F(CurveTest, AnUnknownKeyGetsNothingThroughAndIsCounted) {
  auto intruder = Client(&bad_);
  ASSERT_TRUE(intruder->Send(Ping(1)).ok());  // queued; never delivered
  EXPECT_FALSE(server_->Receive(milliseconds(500)).has_value());
  EXPECT_GE(auth_->refused(), 1);
  EXPECT_EQ(auth_->accepted(), 0);
  // The server still serves the authorized client.
  auto client = Client(&good_);
  ASSERT_TRUE(client->Send(Ping(3), {}, false).ok());
  auto got = server_->Receive(milliseconds(5000));
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->message.snapshot_request().have_version(), 3u);
}

TEST_F(CurveTest, AClientWithoutKeysGetsNothingThrough) {
  auto plain = Client(nullptr);
  ASSERT_TRUE(plain->Send(Ping(1)).ok());
  EXPECT_FALSE(server_->Receive(milliseconds(500)).has_value());
}

TEST(CurveKeysTest, KeyFilesRoundTripAndBadOnesAreNamed) {
  auto dir = io::TempDirectory::Create();
  ASSERT_TRUE(dir.ok());
  auto keys = GenerateCurveKeyPair();
  ASSERT_TRUE(keys.ok());
  EXPECT_TRUE(IsZ85Key(keys->public_key));
  ASSERT_TRUE(WriteCurveKeyFiles(dir->path(), "actor-0", *keys).ok());
  auto read = ReadCurveKeyFile(dir->File("actor-0.key"));
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->secret_key, keys->secret_key);
  EXPECT_EQ(*ReadCurvePublicKey(dir->File("actor-0.pub")), keys->public_key);
  auto allowed = LoadAuthorizedKeys(dir->path());
  ASSERT_TRUE(allowed.ok());
  EXPECT_EQ(allowed->count(keys->public_key), 1u);

  ASSERT_TRUE(io::WriteFileAtomically(dir->File("broken.pub"), "not a key\n").ok());
  auto broken = LoadAuthorizedKeys(dir->path());
  ASSERT_FALSE(broken.ok());
  EXPECT_NE(broken.status().message().find("broken.pub"), std::string::npos);
  EXPECT_FALSE(WriteCurveKeyFiles(dir->path(), "../x", *keys).ok());
}

TEST(SocketSecurityTest, BindingBeyondThisMachineNeedsCurveOrInsecure) {
  proto::SecurityConfig none;
  EXPECT_TRUE(CheckBindAllowed("tcp://127.0.0.1:7460", none).ok());
  EXPECT_TRUE(CheckBindAllowed("inproc://x", none).ok());
  Status refused = CheckBindAllowed("tcp://0.0.0.0:7460", none);
  EXPECT_EQ(refused.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.message().find("--insecure"), std::string::npos);
  proto::SecurityConfig insecure;
  insecure.set_insecure(true);
  EXPECT_TRUE(CheckBindAllowed("tcp://0.0.0.0:7460", insecure).ok());
  proto::SecurityConfig curve;
  curve.set_server_key("/keys/server.key");
  EXPECT_TRUE(CheckBindAllowed("tcp://10.0.0.5:7460", curve).ok());
}

TEST(ClientRolesTest, RolesFilesBindKeysToRolesAndAKeyWithoutOneMayTakeAny) {
  auto dir = io::TempDirectory::Create("spirl_roles_");
  ASSERT_TRUE(dir.ok());
  auto actor = GenerateCurveKeyPair(), learner = GenerateCurveKeyPair(),
       legacy = GenerateCurveKeyPair();
  ASSERT_TRUE(actor.ok() && learner.ok() && legacy.ok());
  ASSERT_TRUE(WriteCurveKeyFiles(dir->path(), "actor-0", *actor).ok());
  ASSERT_TRUE(WriteCurveKeyFiles(dir->path(), "learner", *learner).ok());
  ASSERT_TRUE(WriteCurveKeyFiles(dir->path(), "old", *legacy).ok());
  ASSERT_TRUE(io::WriteFileAtomically(dir->File("actor-0.roles"), "actor\n").ok());
  ASSERT_TRUE(io::WriteFileAtomically(dir->File("learner.roles"), "learner, observer").ok());
  auto roles = ClientRoles::Load(dir->path());
  ASSERT_TRUE(roles.ok()) << roles.status().ToString();
  EXPECT_TRUE(roles->Check(actor->public_key, proto::ACTOR).ok());
  const Status refused = roles->Check(actor->public_key, proto::LEARNER);
  EXPECT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("'actor-0' may take the roles [actor], not learner"),
            std::string::npos)
      << refused.ToString();
  EXPECT_TRUE(roles->Check(learner->public_key, proto::OBSERVER).ok());
  EXPECT_FALSE(roles->Check(learner->public_key, proto::ACTOR).ok());
  EXPECT_TRUE(roles->Check(legacy->public_key, proto::LEARNER).ok());
  EXPECT_FALSE(roles->Check("", proto::ACTOR).ok());  // CURVE on, but no key on the connection
  // Without CURVE nothing is enforced.
  EXPECT_TRUE(ClientRoles().Check("", proto::LEARNER).ok());

  ASSERT_TRUE(io::WriteFileAtomically(dir->File("old.roles"), "actor,admin").ok());
  auto bad = ClientRoles::Load(dir->path());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("old.roles"), std::string::npos) << bad.status().ToString();
  EXPECT_NE(bad.status().message().find("'admin'"), std::string::npos) << bad.status().ToString();
}

}  // namespace
}  // namespace spirl::net
