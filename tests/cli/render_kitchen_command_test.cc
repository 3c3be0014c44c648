// Runs the real `spirl render-kitchen` binary: a filmstrip PNG and a GIF of a dataset
// episode and of a scripted one (skipped, with the reason, where no off-screen GL context
// can be made), and usage errors.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "common/io/temp_dir.h"
#include "tests/shell_command.h"

namespace {

// Runs `command` with stderr folded into stdout; returns its exit status and output.
int RunCommand(const std::string& command, std::string* out) {
  return ::spirl::testing_support::RunShellCommand(command + " 2>&1", out);
}

TEST(KitchenRenderCommandTest, WritesAFilmstripAndAGifOfADatasetEpisodeAndOfAScriptedOne) {
  if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
  auto dir = spirl::io::TempDirectory::Create("spirl_kitchen_render_");
  ASSERT_TRUE(dir.ok());
  const std::string data = dir->File("k.spirlds");
  std::string out;
  ASSERT_EQ(RunCommand(std::string(SPIRL_BINARY) + " collect --domain kitchen -n 1 -o " + data +
                           " --no-progress",
                       &out),
            0)
      << out;
  const std::string png = dir->File("k.png"), gif = dir->File("k.gif");
  std::string rendered;
  const int code = RunCommand(std::string(SPIRL_BINARY) + " render-kitchen --dataset " + data +
                                  " --frames 3 --width 96 --height 72 -o " + png + " --gif " + gif +
                                  " --gif-stride 20",
                              &rendered);
  if (code == 1 && rendered.find("EGL") != std::string::npos)
    GTEST_SKIP() << "no off-screen GL here: " << rendered;
  ASSERT_EQ(code, 0) << rendered;
  EXPECT_NE(rendered.find("\"frames\":3"), std::string::npos) << rendered;
  EXPECT_GT(std::filesystem::file_size(png), 500u);
  EXPECT_GT(std::filesystem::file_size(gif), 500u);
  std::string scripted;
  ASSERT_EQ(RunCommand(std::string(SPIRL_BINARY) +
                           " render-kitchen --subtasks light_switch --frames 2 --width 64 "
                           "--height 48 -o " +
                           dir->File("s.png"),
                       &scripted),
            0)
      << scripted;
  EXPECT_NE(scripted.find("return 1"), std::string::npos) << scripted;
}

TEST(KitchenRenderCommandTest, RefusesAnUnknownSubtaskWithTheUsageExitCode) {
  if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
  std::string out;
  EXPECT_EQ(
      RunCommand(std::string(SPIRL_BINARY) + " render-kitchen --subtasks toaster -o /dev/null",
                 &out),
      2);
  EXPECT_NE(out.find("toaster"), std::string::npos) << out;
}

}  // namespace
