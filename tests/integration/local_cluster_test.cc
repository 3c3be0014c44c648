// `spirl run` end to end at toy scale: it starts every daemon, trains to the budget, writes
// summary.json and the learning curve, restarts an actor killed with SIGKILL, and refuses a
// run directory that holds a previous run.

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <regex>

#include "common/io/atomic_file.h"
#include "common/metrics/metrics_table.h"
#include "tests/integration/service_cluster.h"

namespace spirl::integration {
namespace {

std::string ReadOrEmpty(const std::string& path) {
  auto text = io::ReadFile(path);
  return text.ok() ? *text : std::string();
}

class LocalClusterTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto dir = io::TempDirectory::Create("spirl_cluster_");
    ASSERT_TRUE(dir.ok());
    shared_ = new io::TempDirectory(std::move(dir).value());
    MakeSkillModel(*shared_);
  }
  static void TearDownTestSuite() { delete shared_; }

  // A config whose learner stops after `env_steps` low-level steps past warm-up.
  std::string WriteRunConfig(const std::string& name, uint64_t env_steps) {
    proto::ServiceConfig c = SmallServiceConfig(shared_->File(name), shared_->File("skills"));
    c.mutable_train()->set_env_steps(env_steps);
    c.mutable_launch()->set_actors(1);
    const std::string path = shared_->File(name + ".pbtxt");
    WriteConfig(path, c);
    return path;
  }

  // `spirl ARGS` run to completion (2 minutes at most): what it printed (stdout and stderr),
  // or a test failure naming the command and its output.
  static std::string RunSpirl(std::vector<std::string> args, const std::string& name) {
    const std::string log = shared_->File(name + ".out");
    args.insert(args.begin(), SPIRL_BINARY);
    auto child = process::ChildProcess::Start(args, log);
    if (!child.ok()) {
      ADD_FAILURE() << child.status().ToString();
      return "";
    }
    auto exit = child->Wait(milliseconds(120000));
    auto printed = io::ReadFile(log);
    const std::string text = printed.ok() ? *printed : "";
    if (!exit.has_value() || !exit->ok()) ADD_FAILURE() << "spirl " << args[1] << ":\n" << text;
    return text;
  }

  static io::TempDirectory* shared_;
};
io::TempDirectory* LocalClusterTest::shared_ = nullptr;

TEST_F(LocalClusterTest, TrainsToTheBudgetAndWritesTheSummaryAndLearningCurve) {
  const std::string config = WriteRunConfig("budget", 4000);
  auto run =
      process::ChildProcess::Start({SPIRL_BINARY, "run", config}, shared_->File("budget.out"));
  ASSERT_TRUE(run.ok());
  auto exit = run->Wait(milliseconds(240000));
  ASSERT_TRUE(exit.has_value()) << "spirl run did not finish; see " << shared_->File("budget.out");
  ASSERT_TRUE(exit->ok()) << exit->ToString() << "\n" << *io::ReadFile(shared_->File("budget.out"));
  const std::string dir = shared_->File("budget");
  auto summary = io::ReadFile(dir + "/summary.json");
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  EXPECT_NE(summary->find("\"completed\": true"), std::string::npos) << *summary;
  std::smatch steps;
  ASSERT_TRUE(std::regex_search(*summary, steps, std::regex("\"env_steps\": ([0-9]+)")));
  EXPECT_GE(std::stoll(steps[1]), 4000);
  EXPECT_TRUE(std::filesystem::exists(dir + "/learning_curve.svg"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/metrics.csv"));
  // The summary's initial figures are the evaluator's first row (the untrained snapshot's).
  auto evaluations = metrics::ReadMetricsCsv(dir + "/metrics.csv");
  ASSERT_TRUE(evaluations.ok() && !evaluations->rows.empty());
  std::smatch initial;
  ASSERT_TRUE(std::regex_search(*summary, initial,
                                std::regex("\"initial_success_rate\": ([0-9.]+),\\s*"
                                           "\"initial_updates\": ([0-9]+)")))
      << *summary;
  EXPECT_NEAR(std::stod(initial[1]), evaluations->Column("success_rate").front(), 1e-4);
  EXPECT_EQ(std::stoll(initial[2]), static_cast<long long>(evaluations->Column("updates").front()));
  EXPECT_TRUE(std::filesystem::exists(dir + "/learner_metrics.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/agent.spirlts"));
  for (const char* log : {"replay", "learner", "evaluator", "actor-0"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/logs/" + log + ".log")) << log;
  }
  // `spirl evaluate` scores the service run's agent on the task of its service_config.pbtxt.
  const std::string out =
      RunSpirl({"evaluate", dir, "--episodes", "2", "--mode", "deterministic"}, "evaluate");
  EXPECT_NE(out.find("\"policy\":\"agent\",\"episodes\":2"), std::string::npos) << out;
  EXPECT_NE(out.find("\"deterministic\":{\"success_rate\":"), std::string::npos) << out;
  // `spirl export` makes it a self-contained directory that scores the same episodes.
  const std::string exported = shared_->File("budget_exported");
  RunSpirl({"export", dir, exported}, "export");
  const std::string rescored =
      RunSpirl({"evaluate", exported, "--episodes", "2", "--mode", "deterministic"}, "rescore");
  auto json_of = [](const std::string& text) {
    const size_t at = text.find("\"episodes\"");
    return at == std::string::npos ? text : text.substr(at);
  };
  EXPECT_EQ(json_of(rescored), json_of(out));
  // And the service config file itself, acted on by its prior (the step-0 check).
  const std::string prior = RunSpirl(
      {"evaluate", config, "--prior", "--episodes", "1", "--mode", "deterministic"}, "prior");
  EXPECT_NE(prior.find("\"policy\":\"prior\""), std::string::npos) << prior;
}

TEST_F(LocalClusterTest, AnActorKilledWithSigkillIsRestarted) {
  const std::string config = WriteRunConfig("restart", 100000000);
  const std::string out = shared_->File("restart.out");
  auto run = process::ChildProcess::Start({SPIRL_BINARY, "run", config}, out);
  ASSERT_TRUE(run.ok());
  // The launcher prints "actor-0 started (pid N)".
  const std::regex started("actor-0 started \\(pid ([0-9]+)\\)");
  std::smatch match;
  std::string text;
  ASSERT_TRUE(WaitUntil(
      [&] {
        text = ReadOrEmpty(out);
        return std::regex_search(text, match, started);
      },
      milliseconds(120000)))
      << text;
  const pid_t actor = static_cast<pid_t>(std::stol(match[1]));
  ASSERT_EQ(::kill(actor, SIGKILL), 0);
  EXPECT_TRUE(WaitUntil(
      [&] {
        text = ReadOrEmpty(out);
        return text.find("actor-0 ended (killed by signal 9") != std::string::npos &&
               std::regex_search(text.substr(text.find("restarting")), started);
      },
      milliseconds(60000)))
      << text;
  // Ctrl-C (SIGINT) stops everything cleanly and still writes the summary.
  run->Signal(SIGINT);
  auto exit = run->Wait(milliseconds(120000));
  ASSERT_TRUE(exit.has_value());
  EXPECT_TRUE(exit->ok()) << exit->ToString();
  auto summary = io::ReadFile(shared_->File("restart") + "/summary.json");
  ASSERT_TRUE(summary.ok());
  EXPECT_NE(summary->find("\"restarts\": 1"), std::string::npos) << *summary;
  EXPECT_NE(summary->find("\"completed\": false"), std::string::npos) << *summary;
}

TEST_F(LocalClusterTest, ALearnerKilledBeforeItsFirstCheckpointRestartsAfresh) {
  proto::ServiceConfig c = SmallServiceConfig(shared_->File("early"), shared_->File("skills"));
  c.mutable_train()->set_env_steps(100000000);
  c.mutable_launch()->set_actors(1);
  c.mutable_learner()->set_checkpoint_every(100000000);  // never reached in this test
  const std::string config = shared_->File("early.pbtxt");
  WriteConfig(config, c);
  const std::string out = shared_->File("early.out");
  const std::string learner_log = shared_->File("early") + "/logs/learner.log";
  auto run = process::ChildProcess::Start({SPIRL_BINARY, "run", config}, out);
  ASSERT_TRUE(run.ok());
  const std::regex started("learner started \\(pid ([0-9]+)\\)");
  std::smatch match;
  std::string text;
  ASSERT_TRUE(WaitUntil(
      [&] {
        text = ReadOrEmpty(out);
        return std::regex_search(text, match, started) &&
               ReadOrEmpty(learner_log).find("learner: params on") != std::string::npos;
      },
      milliseconds(120000)))
      << text;
  ASSERT_EQ(::kill(static_cast<pid_t>(std::stol(match[1])), SIGKILL), 0);
  // The restarted learner must serve again (a --resume without a checkpoint would fail).
  auto serving_count = [&] {
    const std::string log = ReadOrEmpty(learner_log);
    int n = 0;
    for (size_t at = log.find("learner: params on"); at != std::string::npos;
         at = log.find("learner: params on", at + 1))
      ++n;
    return n;
  };
  EXPECT_TRUE(WaitUntil([&] { return serving_count() >= 2; }, milliseconds(60000)))
      << ReadOrEmpty(out) << "\n"
      << ReadOrEmpty(learner_log);
  run->Signal(SIGINT);
  auto exit = run->Wait(milliseconds(120000));
  ASSERT_TRUE(exit.has_value());
  EXPECT_TRUE(exit->ok()) << exit->ToString() << "\n" << ReadOrEmpty(out);
}

TEST_F(LocalClusterTest, ARunDirectoryWithAPreviousRunIsRefusedWithoutResume) {
  const std::string config = WriteRunConfig("previous", 1000);
  std::filesystem::create_directories(shared_->File("previous"));
  ASSERT_TRUE(
      io::WriteFileAtomically(shared_->File("previous") + "/learner_checkpoint.spirlts", "x").ok());
  auto run =
      process::ChildProcess::Start({SPIRL_BINARY, "run", config}, shared_->File("previous.out"));
  ASSERT_TRUE(run.ok());
  auto exit = run->Wait(milliseconds(60000));
  ASSERT_TRUE(exit.has_value());
  EXPECT_EQ(exit->exit_code, 2);
  EXPECT_NE(io::ReadFile(shared_->File("previous.out"))->find("--resume"), std::string::npos);
}

}  // namespace
}  // namespace spirl::integration
