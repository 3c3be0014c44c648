// `spirl actor` as a process: exit codes for a refusal and for a clean stop on SIGTERM.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/config/text_config.h"
#include "common/io/temp_dir.h"
#include "common/model/skill_model_config.h"
#include "common/model/skill_model_io.h"
#include "tests/actor/service/fakes.h"

extern char** environ;

namespace spirl::actor {
namespace {

using fakes::FakeLearner;
using fakes::FakeReplay;

// Writes a small random skill model and a service config for the demo maze into `dir`.
std::string WriteConfig(const io::TempDirectory& dir) {
  proto::SkillModelSpec spec;
  spec.mutable_model()->set_hidden(16);
  spec.mutable_model()->set_prior_layers(2);
  config::ConfigErrors errors;
  model::ResolveSkillModelConfig(spec.mutable_model(), "maze", errors);
  spec.set_domain("maze");
  spec.set_action_dim(2);
  spec.set_prior_input_dim(18);
  nn::Rng rng(1);
  model::SkillModel skill(spec.model(), model::DimsOf(spec), &rng);
  std::filesystem::create_directories(dir.File("skill"));
  EXPECT_TRUE(model::SaveSkillModel(dir.File("skill"), spec, &skill).ok());
  proto::ServiceConfig config;
  config.mutable_train()->set_skill_model(dir.File("skill"));
  config.mutable_train()->mutable_env()->set_layout("demo");
  config.mutable_train()->mutable_run()->set_run_dir(dir.File("run"));
  config.mutable_actor()->set_envs(2);
  const std::string path = dir.File("service.pbtxt");
  EXPECT_TRUE(config::SaveTextConfig(path, config).ok());
  return path;
}

// Starts `spirl actor ...` with stderr to `log`; returns its pid.
pid_t Spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> argv_storage = {SPIRL_BINARY, "actor"};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, SPIRL_BINARY, &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

int WaitExit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ActorCommandTest, ExitsNonZeroWithTheReasonWhenTheReplayRefusesIt) {
  if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
  auto dir = io::TempDirectory::Create("spirl_actor_cmd_").value();
  FakeReplay replay;
  FakeLearner learner;
  replay.Refuse("config fingerprint differs");
  const std::string config = WriteConfig(dir);
  const pid_t pid = Spawn({config, "--id", "4", "--replay", replay.endpoint(), "--params",
                           learner.params(), "--snapshot", learner.snapshot()},
                          dir.File("stderr.log"));
  EXPECT_EQ(WaitExit(pid), 1);
  const std::string err = ReadAll(dir.File("stderr.log"));
  EXPECT_NE(err.find("config fingerprint differs"), std::string::npos) << err;
  EXPECT_EQ(replay.last_hello().client_id(), "actor-4");
}

TEST(ActorCommandTest, ExitsZeroAfterSigtermWhileWaiting) {
  if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
  auto dir = io::TempDirectory::Create("spirl_actor_cmd_").value();
  FakeReplay replay;
  FakeLearner learner;  // never serves a snapshot
  const std::string config = WriteConfig(dir);
  const pid_t pid = Spawn({config, "--replay", replay.endpoint(), "--params", learner.params(),
                           "--snapshot", learner.snapshot()},
                          dir.File("stderr.log"));
  // The hello is sent after the signal handlers are installed.
  ASSERT_TRUE(replay.WaitUntil([&] { return replay.hellos_locked() > 0; },
                               std::chrono::milliseconds(20000)));
  kill(pid, SIGTERM);
  EXPECT_EQ(WaitExit(pid), 0) << ReadAll(dir.File("stderr.log"));
}

TEST(ActorCommandTest, BadConfigIsAUsageError) {
  if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
  auto dir = io::TempDirectory::Create("spirl_actor_cmd_").value();
  std::ofstream(dir.File("bad.pbtxt")) << "actor { envs: 0 } train { agent { gamma: 7 } }";
  EXPECT_EQ(WaitExit(Spawn({dir.File("bad.pbtxt")}, dir.File("stderr.log"))), 2);
  EXPECT_NE(ReadAll(dir.File("stderr.log")).find("gamma"), std::string::npos);
}

}  // namespace
}  // namespace spirl::actor
