// Runs the real `spirl collect --domain kitchen` binary on a small job: the dataset, the
// JSON summary with per-subtask success, the default config file, and usage errors.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "common/dataset/dataset_reader.h"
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

TEST(KitchenCollectCommandTest, WritesTheDatasetAndReportsEachSubtasksSuccess) {
  if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
  auto dir = spirl::io::TempDirectory::Create("spirl_kitchen_cli_");
  ASSERT_TRUE(dir.ok());
  const std::string data = dir->File("kitchen.spirlds");
  std::string out;
  ASSERT_EQ(RunShellCommand(std::string(SPIRL_BINARY) + " collect --domain kitchen " +
                                SPIRL_SOURCE_DIR "/deploy/configs/kitchen/kitchen_collect.pbtxt" +
                                " -n 4 --seed 3 -o " + data + " 2>/dev/null",
                            &out),
            0);
  const std::string summary = LastLine(out);
  EXPECT_EQ(summary.front(), '{');
  EXPECT_EQ(summary.back(), '}');
  EXPECT_NE(summary.find("\"domain\":\"kitchen\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"episodes\":4,"), std::string::npos) << summary;
  for (const char* name : {"microwave", "kettle", "burner_knob", "light_switch"})
    EXPECT_NE(summary.find(std::string("\"") + name + "\":{\"attempted\":"), std::string::npos)
        << name << " in " << summary;
  auto reader = spirl::dataset::DatasetReader::Open(data);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  EXPECT_EQ((*reader)->header().domain, "kitchen");
  EXPECT_EQ((*reader)->header().obs_dim, 31);
}

TEST(KitchenCollectCommandTest, PrintsTheResolvedConfigAndRefusesMazeFlags) {
  if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
  std::string printed;
  ASSERT_EQ(RunShellCommand(std::string(SPIRL_BINARY) +
                                " collect --domain kitchen --print-config --action-noise 0.2",
                            &printed),
            0);
  EXPECT_NE(printed.find("out: \"data/kitchen.spirlds\""), std::string::npos) << printed;
  EXPECT_NE(printed.find("action_noise: 0.2"), std::string::npos) << printed;
  EXPECT_NE(printed.find("max_steps: 280"), std::string::npos) << printed;
  std::string refused;
  EXPECT_EQ(RunShellCommand(std::string(SPIRL_BINARY) + " collect --domain kitchen --rows 5 2>&1",
                            &refused),
            2);
  EXPECT_NE(refused.find("maze flag"), std::string::npos) << refused;
}

}  // namespace
