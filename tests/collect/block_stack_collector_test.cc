// Block-stacking collection: dataset round trip, independence of the worker count, option
// checks, and the `spirl collect --domain block_stack` command.
#include "collect/block_stack/block_stack_collector.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "common/dataset/dataset_reader.h"
#include "common/dataset/dataset_writer.h"
#include "common/io/temp_dir.h"
#include "tests/shell_command.h"

namespace spirl::collect {
namespace {

BlockStackCollectOptions Small(int episodes, int workers) {
  BlockStackCollectOptions options;
  options.num_episodes = episodes;
  options.num_workers = workers;
  options.seed = 42;
  return options;
}

std::vector<dataset::Episode> Collect(const BlockStackCollectOptions& options,
                                      BlockStackCollectSummary* summary = nullptr) {
  std::vector<dataset::Episode> episodes;
  auto result = CollectBlockStackEpisodes(options, [&](const dataset::Episode& e) {
    episodes.push_back(e);
    return OkStatus();
  });
  EXPECT_TRUE(result.ok()) << result.status().ToString();
  if (summary != nullptr && result.ok()) *summary = *result;
  return episodes;
}

TEST(BlockStackCollectorTest, DatasetRoundTripsWithTheHeaderAndEveryEpisode) {
  const BlockStackCollectOptions options = Small(12, 2);
  auto dir = io::TempDirectory::Create("spirl_block_collect_");
  ASSERT_TRUE(dir.ok());
  const std::string path = dir->File("blocks.spirlds");
  auto writer = dataset::DatasetWriter::Create(path, BlockStackDatasetHeader(options));
  ASSERT_TRUE(writer.ok()) << writer.status().ToString();
  std::vector<dataset::Episode> written;
  auto summary = CollectBlockStackEpisodes(options, [&](const dataset::Episode& e) {
    written.push_back(e);
    return (*writer)->Append(e);
  });
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  ASSERT_TRUE((*writer)->Close().ok());
  EXPECT_EQ(summary->episodes, 12);
  EXPECT_GT(summary->towers_attempted, 12);
  EXPECT_GT(summary->success_rate(), 0.8);

  auto reader = dataset::DatasetReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  const dataset::DatasetHeader& header = (*reader)->header();
  EXPECT_EQ(header.domain, "block_stack");
  EXPECT_EQ(header.obs_dim, 8 + 3 * 5 + 2 * 4);
  EXPECT_EQ(header.PartNameOf(8 + 3 * 5), "nearby_blocks");
  EXPECT_EQ(header.action_dim, 3);
  EXPECT_EQ(header.PartNameOf(7), "finger_opening");
  EXPECT_EQ(header.PartNameOf(8), "blocks");
  EXPECT_NE(header.generator.find("num_blocks=5"), std::string::npos);
  dataset::Episode episode;
  size_t k = 0;
  while (true) {
    auto more = (*reader)->Next(&episode);
    ASSERT_TRUE(more.ok()) << more.status().ToString();
    if (!*more) break;
    ASSERT_LT(k, written.size());
    EXPECT_EQ(episode.seed, written[k].seed);
    EXPECT_EQ(episode.success, written[k].success);
    EXPECT_EQ(episode.observations, written[k].observations);
    EXPECT_EQ(episode.actions, written[k].actions);
    EXPECT_EQ(episode.rewards, written[k].rewards);
    ++k;
  }
  EXPECT_EQ(k, written.size());
}

TEST(BlockStackCollectorTest, OutputDoesNotDependOnTheNumberOfWorkers) {
  const std::vector<dataset::Episode> one = Collect(Small(18, 1));
  const std::vector<dataset::Episode> two = Collect(Small(18, 2));
  ASSERT_EQ(one.size(), 18u);
  ASSERT_EQ(two.size(), 18u);
  for (size_t k = 0; k < one.size(); ++k) {
    EXPECT_EQ(one[k].seed, two[k].seed) << k;
    EXPECT_EQ(one[k].observations, two[k].observations) << k;
    EXPECT_EQ(one[k].actions, two[k].actions) << k;
  }
  EXPECT_NE(one[0].observations, one[1].observations);
}

TEST(BlockStackCollectorTest, RejectsInvalidOptionsNamingTheField) {
  BlockStackCollectOptions options = Small(1, 1);
  options.min_tower_height = 1;
  const Status s = ValidateBlockStackCollectOptions(options);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("min_tower_height"), std::string::npos);
  options = Small(0, 1);
  EXPECT_FALSE(ValidateBlockStackCollectOptions(options).ok());
  options = Small(1, 1);
  options.policy.action_noise = -0.1;
  EXPECT_FALSE(
      CollectBlockStackEpisodes(options, [](const dataset::Episode&) { return OkStatus(); }).ok());
}

using ::spirl::testing_support::RunShellCommand;

TEST(BlockStackCollectorTest, CollectCommandWritesTheDatasetAndReportsTheTowerSuccessRate) {
  if (!std::filesystem::exists(SPIRL_BINARY)) GTEST_SKIP() << "spirl binary not built";
  auto dir = io::TempDirectory::Create("spirl_block_cli_");
  ASSERT_TRUE(dir.ok());
  const std::string data = dir->File("b.spirlds");
  std::string out;
  ASSERT_EQ(RunShellCommand(std::string(SPIRL_BINARY) + " collect --domain block_stack " +
                                SPIRL_SOURCE_DIR +
                                "/deploy/configs/block_stack/block_stack_collect.pbtxt -n 4 -o " +
                                data + " 2>/dev/null",
                            &out),
            0);
  EXPECT_NE(out.find("\"episodes\":4,"), std::string::npos) << out;
  EXPECT_NE(out.find("\"tower_success_rate\":"), std::string::npos) << out;
  EXPECT_TRUE(std::filesystem::exists(data));
  std::string refused;
  EXPECT_EQ(RunShellCommand(std::string(SPIRL_BINARY) +
                                " collect --domain block_stack --rows 9 -n 1 -o " + data + " 2>&1",
                            &refused),
            2);
  EXPECT_NE(refused.find("--rows is a maze flag"), std::string::npos) << refused;
}

}  // namespace
}  // namespace spirl::collect
