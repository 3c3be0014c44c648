// `spirl replay` as a process: it writes its endpoint file once bound, serves, stops on
// SIGTERM with a final checkpoint and exit 0, restores that checkpoint on the next start,
// and refuses a corrupt one (exit 1, naming the file).

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include "common/config/service_config.h"
#include "common/io/atomic_file.h"
#include "common/io/temp_dir.h"
#include "common/net/endpoint_file.h"
#include "common/net/protocol.h"
#include "common/net/socket.h"

extern char** environ;

namespace spirl::replay {
namespace {

constexpr std::chrono::milliseconds kTimeout(10000);

pid_t Spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ), 0);
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  EXPECT_EQ(waitpid(pid, &status, 0), pid);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

class ReplayCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
    auto dir = io::TempDirectory::Create("spirl_replay_cli_");
    ASSERT_TRUE(dir.ok());
    dir_ = std::make_unique<io::TempDirectory>(std::move(dir).value());
    config_path_ = dir_->File("service.pbtxt");
    std::ofstream(config_path_) << "train { skill_model: \"unused\" run { run_dir: \""
                                << dir_->File("run")
                                << "\" } replay_capacity: 100 warmup_transitions: 10 }\n";
    auto config = config::LoadServiceConfig(config_path_);
    ASSERT_TRUE(config.ok()) << config.status().ToString();
    fingerprint_ = config::ConfigFingerprint(*config);
  }

  // Starts `spirl replay` and waits for its endpoint file.
  pid_t Start(std::string* endpoint) {
    const std::string endpoint_file =
        dir_->File("endpoint-" + std::to_string(++starts_) + ".pbtxt");
    const pid_t pid = Spawn({SPIRL_BINARY, "replay", config_path_, "--bind", "tcp://127.0.0.1:*",
                             "--endpoint-file", endpoint_file});
    auto endpoints = net::WaitForEndpointFile(endpoint_file, kTimeout);
    EXPECT_TRUE(endpoints.ok()) << endpoints.status().ToString();
    if (endpoints.ok()) *endpoint = endpoints->replay();
    return pid;
  }

  proto::Message Ask(net::Socket& socket, const proto::Message& m) {
    EXPECT_TRUE(socket.Send(m, {}, false).ok());
    auto reply = socket.Receive(kTimeout);
    EXPECT_TRUE(reply.has_value());
    return reply ? reply->message : proto::Message();
  }

  proto::Message Hello(net::Socket& socket) {
    proto::EnvSpec env;
    env.set_obs_dim(2);
    env.set_action_dim(1);
    return Ask(socket, net::MakeHello(proto::ACTOR, "actor-0", env, fingerprint_));
  }

  std::unique_ptr<io::TempDirectory> dir_;
  std::string config_path_, fingerprint_;
  int starts_ = 0;
};

TEST_F(ReplayCliTest, ServesStopsOnSigtermWithACheckpointAndRestoresIt) {
  std::string endpoint;
  pid_t pid = Start(&endpoint);
  {
    net::Socket actor(zmq::socket_type::dealer);
    ASSERT_TRUE(actor.Connect(endpoint).ok());
    ASSERT_TRUE(Hello(actor).hello_reply().accepted());
    proto::Message batch;
    proto::InsertBatch* b = batch.mutable_insert();
    b->set_sequence(1);
    b->set_count(1);
    for (float v : {1.0f, 2.0f}) {
      b->add_obs(v);
      b->add_next_obs(v);
    }
    b->add_action(0.5f);
    b->add_reward(1);
    b->add_done(0);
    b->add_env_steps(1);
    b->add_policy_version(1);
    EXPECT_EQ(Ask(actor, batch).insert_ack().sequence(), 1u);
  }
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  EXPECT_EQ(Wait(pid), 0);
  EXPECT_TRUE(std::filesystem::exists(dir_->File("run/replay/checkpoint.spirlrb")));

  pid = Start(&endpoint);
  {
    net::Socket actor(zmq::socket_type::dealer);
    ASSERT_TRUE(actor.Connect(endpoint).ok());
    EXPECT_EQ(Hello(actor).hello_reply().last_sequence(), 1u);
  }
  ASSERT_EQ(kill(pid, SIGINT), 0);
  EXPECT_EQ(Wait(pid), 0);
}

TEST_F(ReplayCliTest, ACorruptCheckpointMakesItExitWithAFailure) {
  std::filesystem::create_directories(dir_->File("run/replay"));
  ASSERT_TRUE(io::WriteFileAtomically(dir_->File("run/replay/checkpoint.spirlrb"), "garbage").ok());
  const pid_t pid = Spawn({SPIRL_BINARY, "replay", config_path_, "--bind", "tcp://127.0.0.1:*"});
  EXPECT_EQ(Wait(pid), 1);
}

}  // namespace
}  // namespace spirl::replay
