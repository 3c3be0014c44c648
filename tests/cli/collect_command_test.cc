// Runs the real `spirl collect` and `spirl draw-maze` binaries on a small job.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "common/io/temp_dir.h"
#include "tests/shell_command.h"

namespace {

using ::spirl::testing_support::RunShellCommand;

std::string LastLine(const std::string& text) {
  std::string trimmed = text;
  while (!trimmed.empty() && trimmed.back() == '\n') trimmed.pop_back();
  const size_t newline = trimmed.rfind('\n');
  return newline == std::string::npos ? trimmed : trimmed.substr(newline + 1);
}

TEST(CollectCommandTest, WritesTheDatasetAndPrintsAJsonSummaryAsTheLastLine) {
  if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
  auto dir = spirl::io::TempDirectory::Create("spirl_collect_cli_");
  ASSERT_TRUE(dir.ok());
  const std::string data = dir->File("small.spirlds");
  std::string out;
  ASSERT_EQ(RunShellCommand(std::string(SPIRL_BINARY) +
                                " collect -n 30 --rows 12 --cols 12 --max-goal-distance 12 -o " +
                                data + " 2>/dev/null",
                            &out),
            0);
  const std::string summary = LastLine(out);
  EXPECT_EQ(summary.front(), '{');
  EXPECT_EQ(summary.back(), '}');
  EXPECT_NE(summary.find("\"episodes\":30,"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"planner_success_rate\":"), std::string::npos);
  EXPECT_NE(summary.find("\"seconds\":"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(data));

  const std::string svg = dir->File("sample.svg");
  std::string drawn;
  ASSERT_EQ(RunShellCommand(std::string(SPIRL_BINARY) + " draw-maze --dataset " + data +
                                " --panels 2 -o " + svg,
                            &drawn),
            0);
  EXPECT_GT(std::filesystem::file_size(svg), 1000u);
}

TEST(CollectCommandTest, RejectsBadFlagsWithTheUsageExitCode) {
  if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
  std::string out;
  EXPECT_EQ(RunShellCommand(std::string(SPIRL_BINARY) +
                                " collect --min-goal-distance 9 --max-goal-distance 3 2>/dev/null",
                            &out),
            2);
}

}  // namespace
