// The start-up CPU check (cli/cpu_guard.cc): a binary on a CPU that lacks an extension it was
// built for stops before doing anything, exit 1, naming the extension and the portable
// rebuild; on the CPU it was built for it runs. The missing extension is simulated with
// SPIRL_CPU_GUARD_PRETEND_MISSING (every supported build uses AVX2).

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace spirl::cli {
namespace {

struct Result {
  int exit_code = -1;
  std::string output;
};

Result RunHelp(const std::string& pretend_missing) {
  const std::string command = "SPIRL_CPU_GUARD_PRETEND_MISSING=" + pretend_missing + " " +
                              std::string(SPIRL_BINARY) + " --help 2>&1";
  Result result;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer;
  size_t n = 0;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

class CpuGuardTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
  }
};

TEST_F(CpuGuardTest, AMissingExtensionStopsTheBinaryWithTheRebuildCommand) {
  const Result r = RunHelp("avx2");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("lacks: avx2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("-DSPIRL_ARCH=x86-64-v3"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("Subcommands"), std::string::npos) << "the command ran:\n" << r.output;
}

TEST_F(CpuGuardTest, OnTheBuildMachineTheBinaryRuns) {
  const Result r = RunHelp("no-such-extension");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("Subcommands"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("lacks"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace spirl::cli
