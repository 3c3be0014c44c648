// ChildProcess: exit codes and signals are reported, output goes to the log, Stop escalates
// from SIGTERM to SIGKILL.

#include "common/process/child_process.h"

#include <gtest/gtest.h>

#include <csignal>

#include "common/io/atomic_file.h"
#include "common/io/temp_dir.h"

namespace spirl::process {
namespace {

using std::chrono::milliseconds;

TEST(ChildProcessTest, ReportsTheExitCodeAndWritesOutputToTheLog) {
  auto dir = io::TempDirectory::Create();
  ASSERT_TRUE(dir.ok());
  auto child =
      ChildProcess::Start({"/bin/sh", "-c", "echo hello; echo oops >&2; exit 3"}, dir->File("log"));
  ASSERT_TRUE(child.ok()) << child.status().ToString();
  auto exit = child->Wait(milliseconds(10000));
  ASSERT_TRUE(exit.has_value());
  EXPECT_EQ(exit->exit_code, 3);
  EXPECT_FALSE(exit->ok());
  auto log = io::ReadFile(dir->File("log"));
  ASSERT_TRUE(log.ok());
  EXPECT_NE(log->find("hello"), std::string::npos);
  EXPECT_NE(log->find("oops"), std::string::npos);
}

TEST(ChildProcessTest, AMissingProgramExitsWith127) {
  auto child = ChildProcess::Start({"/nonexistent/program"}, "");
  ASSERT_TRUE(child.ok());
  auto exit = child->Wait(milliseconds(10000));
  ASSERT_TRUE(exit.has_value());
  EXPECT_EQ(exit->exit_code, 127);
}

TEST(ChildProcessTest, StopEscalatesToSigkillForAChildThatIgnoresSigterm) {
  auto dir = io::TempDirectory::Create();
  ASSERT_TRUE(dir.ok());
  // The child says it is ready only after installing its SIGTERM trap.
  const std::string ready = dir->File("ready");
  auto child = ChildProcess::Start(
      {"/bin/sh", "-c", "trap '' TERM; touch " + ready + "; while :; do sleep 0.05; done"}, "");
  ASSERT_TRUE(child.ok());
  for (int i = 0; i < 1000 && !io::ReadFile(ready).ok(); ++i)
    ASSERT_FALSE(child->Wait(milliseconds(10)).has_value());
  ASSERT_TRUE(io::ReadFile(ready).ok());
  ExitInfo e = child->Stop(milliseconds(200));
  EXPECT_EQ(e.signal, SIGKILL) << e.ToString();
  EXPECT_FALSE(child->running());
}

TEST(ChildProcessTest, PollIsEmptyWhileRunningAndSignalEndsIt) {
  auto child = ChildProcess::Start({"/bin/sh", "-c", "while :; do sleep 0.05; done"}, "");
  ASSERT_TRUE(child.ok());
  EXPECT_FALSE(child->Poll().has_value());
  child->Signal(SIGTERM);
  auto exit = child->Wait(milliseconds(10000));
  ASSERT_TRUE(exit.has_value());
  EXPECT_EQ(exit->signal, SIGTERM);
}

}  // namespace
}  // namespace spirl::process
