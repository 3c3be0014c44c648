// `spirl learner` as a process against a fake replay over tcp://127.0.0.1: it writes its
// endpoint file once bound, serves version 1 at once, trains to the budget and prints its
// JSON line; SIGTERM / SIGINT checkpoint and exit 0, and --resume serves a newer version.

#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/io/temp_dir.h"
#include "common/net/endpoint_file.h"
#include "common/process/child_process.h"
#include "tests/learner/service/test_support.h"

namespace spirl::learner {
namespace {

using testing::FakeReplay;
using testing::FakeReplayOptions;

constexpr std::chrono::milliseconds kTimeout(20000);

class LearnerCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
    auto dir = io::TempDirectory::Create("spirl_learner_cli_");
    ASSERT_TRUE(dir.ok());
    dir_ = std::make_unique<io::TempDirectory>(std::move(dir).value());
    Status saved = testing::SaveSmallSkillModel(dir_->File("skills"));
    ASSERT_TRUE(saved.ok()) << saved.ToString();
  }

  std::string WriteConfig(const std::string& replay, uint64_t env_steps) {
    const std::string path = dir_->File("service.pbtxt");
    std::ofstream(path) << "train { skill_model: \"" << dir_->File("skills")
                        << "\" run { run_dir: \"" << dir_->File("run") << "\" seed: 1 }\n"
                        << "  env { layout: \"demo\" } env_steps: " << env_steps
                        << " warmup_transitions: 10\n"
                        << "  agent { batch_size: 8 critic_hidden: 16 critic_hidden: 16 } }\n"
                        << "learner { replay: \"" << replay
                        << "\" publish_every: 2 checkpoint_every: 100 }\n";
    return path;
  }

  StatusOr<process::ChildProcess> Start(const std::string& config, const std::string& endpoint_file,
                                        const std::string& log, bool resume = false) {
    std::vector<std::string> argv = {SPIRL_BINARY,        "learner",           config,
                                     "--params-bind",     "tcp://127.0.0.1:*", "--snapshot-bind",
                                     "tcp://127.0.0.1:*", "--endpoint-file",   endpoint_file};
    if (resume) argv.push_back("--resume");
    return process::ChildProcess::Start(argv, log);
  }

  static std::string Read(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  // Asks the learner's snapshot socket for its current version.
  static uint64_t AskVersion(const std::string& snapshot_endpoint) {
    net::Socket dealer(zmq::socket_type::dealer);
    EXPECT_TRUE(dealer.Connect(snapshot_endpoint).ok());
    proto::Message request;
    request.mutable_snapshot_request()->set_have_version(0);
    EXPECT_TRUE(dealer.Send(request).ok());
    auto reply = dealer.Receive(kTimeout);
    if (!reply || !reply->status.ok() || !reply->message.has_snapshot()) {
      ADD_FAILURE() << "no snapshot from " << snapshot_endpoint;
      return 0;
    }
    EXPECT_GT(reply->message.snapshot().policy().tensors_size(), 0);
    return reply->message.snapshot().version();
  }

  std::unique_ptr<io::TempDirectory> dir_;
};

TEST_F(LearnerCommandTest, TrainsToTheBudgetAndPrintsItsJsonLine) {
  FakeReplay replay({.bind = "tcp://127.0.0.1:*"});
  const std::string config = WriteConfig(replay.endpoint(), 50);  // 6 updates (see the daemon test)
  auto child = Start(config, dir_->File("endpoints.pbtxt"), dir_->File("learner.log"));
  ASSERT_TRUE(child.ok()) << child.status().ToString();
  auto exit = child->Wait(kTimeout);
  ASSERT_TRUE(exit.has_value()) << Read(dir_->File("learner.log"));
  EXPECT_TRUE(exit->ok()) << exit->ToString() << "\n" << Read(dir_->File("learner.log"));
  const std::string log = Read(dir_->File("learner.log"));
  EXPECT_NE(log.find("{\"run_dir\":\"" + dir_->File("run") +
                     "\",\"env_steps\":50,\"updates\":6,\"version\":4,"
                     "\"stopped\":false}"),
            std::string::npos)
      << log;
  auto endpoints =
      net::WaitForEndpointFile(dir_->File("endpoints.pbtxt"), std::chrono::milliseconds(0));
  ASSERT_TRUE(endpoints.ok()) << endpoints.status().ToString();
  EXPECT_EQ(endpoints->params().rfind("tcp://127.0.0.1:", 0), 0u) << endpoints->params();
  EXPECT_EQ(endpoints->snapshot().rfind("tcp://127.0.0.1:", 0), 0u) << endpoints->snapshot();
  EXPECT_TRUE(std::filesystem::exists(dir_->File("run/agent.spirlts")));
  EXPECT_TRUE(std::filesystem::exists(dir_->File("run/learner_metrics.csv")));
}

TEST_F(LearnerCommandTest, SignalsCheckpointAndExitZeroAndResumeServesANewerVersion) {
  FakeReplay replay({.bind = "tcp://127.0.0.1:*", .hold = true});  // never a batch
  const std::string config = WriteConfig(replay.endpoint(), 1000);
  for (int signal : {SIGTERM, SIGINT}) {
    SCOPED_TRACE(signal);
    const bool resume = signal == SIGINT;
    const std::string endpoint_file = dir_->File("endpoints_" + std::to_string(signal) + ".pbtxt");
    const std::string log = dir_->File("learner_" + std::to_string(signal) + ".log");
    auto child = Start(config, endpoint_file, log, resume);
    ASSERT_TRUE(child.ok()) << child.status().ToString();
    auto endpoints = net::WaitForEndpointFile(endpoint_file, kTimeout);
    ASSERT_TRUE(endpoints.ok()) << endpoints.status().ToString() << "\n" << Read(log);
    // Before any update: version 1; after the resume: above anything the first process could
    // have published after its checkpoint (checkpoint_every 100 / publish_every 2 = 50 more).
    EXPECT_EQ(AskVersion(endpoints->snapshot()), resume ? 1u + 50u + 1u : 1u);
    child->Signal(signal);
    auto exit = child->Wait(kTimeout);
    ASSERT_TRUE(exit.has_value());
    EXPECT_TRUE(exit->ok()) << exit->ToString() << "\n" << Read(log);
    EXPECT_NE(Read(log).find("\"stopped\":true}"), std::string::npos) << Read(log);
    EXPECT_TRUE(std::filesystem::exists(dir_->File("run/learner_checkpoint.spirlts")));
  }
}

TEST_F(LearnerCommandTest, AMissingConfigIsAUsageError) {
  auto child = process::ChildProcess::Start({SPIRL_BINARY, "learner", dir_->File("nope.pbtxt")},
                                            dir_->File("log"));
  ASSERT_TRUE(child.ok());
  auto exit = child->Wait(kTimeout);
  ASSERT_TRUE(exit.has_value());
  EXPECT_NE(exit->exit_code, 0);
}

}  // namespace
}  // namespace spirl::learner
