#include "common/dataset/dataset_stats.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <vector>

#include "common/dataset/dataset_writer.h"
#include "common/dataset/running_stats.h"
#include "common/io/temp_dir.h"

namespace spirl::dataset {
namespace {

using ::testing::HasSubstr;

DatasetHeader TwoByOneHeader() {
  DatasetHeader header;
  header.domain = "test";
  header.obs_dim = 2;
  header.action_dim = 1;
  return header;
}

Episode MakeEpisode(std::vector<float> obs, std::vector<float> actions, std::vector<float> rewards,
                    bool success) {
  Episode e;
  e.observations = std::move(obs);
  e.actions = std::move(actions);
  e.rewards = std::move(rewards);
  e.success = success;
  return e;
}

TEST(RunningStatsTest, ComputesMeanPopulationStdMinAndMax) {
  RunningStats stats;
  for (double x : {2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0}) stats.Add(x);
  const SummaryStats s = stats.Summary();
  EXPECT_EQ(s.count, 8);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_DOUBLE_EQ(s.std, 2.0);
  EXPECT_EQ(s.min, 2.0);
  EXPECT_EQ(s.max, 9.0);
}

TEST(RunningStatsTest, StaysAccurateForALargeOffset) {
  RunningStats stats;
  for (int i = 0; i < 100000; ++i) stats.Add(1e8 + (i % 2 == 0 ? 1.0 : -1.0));
  EXPECT_NEAR(stats.Summary().mean, 1e8, 1e-6);
  EXPECT_NEAR(stats.Summary().std, 1.0, 1e-6);
}

TEST(RunningStatsTest, IsAllZeroWithoutValues) {
  const SummaryStats s = RunningStats().Summary();
  EXPECT_EQ(s.count, 0);
  EXPECT_EQ(s.mean, 0.0);
  EXPECT_EQ(s.std, 0.0);
  EXPECT_EQ(s.min, 0.0);
  EXPECT_EQ(s.max, 0.0);
}

TEST(ScanDatasetTest, ComputesEpisodeAndPerDimensionStatistics) {
  auto dir = io::TempDirectory::Create("dataset_stats_test_", ::testing::TempDir());
  ASSERT_TRUE(dir.ok());
  const std::string path = dir->File("d.spirlds");
  auto writer = DatasetWriter::Create(path, TwoByOneHeader());
  ASSERT_TRUE(writer.ok());
  // Episode A: 1 step; episode B: 3 steps.
  ASSERT_TRUE((*writer)->Append(MakeEpisode({1, 10}, {0.5f}, {1}, true)).ok());
  ASSERT_TRUE(
      (*writer)
          ->Append(MakeEpisode({2, 20, 3, 30, 6, 60}, {-0.5f, 0.5f, 1.5f}, {0, 0, 2}, false))
          .ok());
  ASSERT_TRUE((*writer)->Close().ok());

  StatusOr<DatasetStats> stats = ScanDataset(path);
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  EXPECT_EQ(stats->header.domain, "test");
  EXPECT_EQ(stats->episodes, 2);
  EXPECT_EQ(stats->steps, 4);
  EXPECT_EQ(stats->min_length, 1);
  EXPECT_EQ(stats->max_length, 3);
  EXPECT_DOUBLE_EQ(stats->mean_length, 2.0);
  EXPECT_DOUBLE_EQ(stats->success_fraction, 0.5);
  ASSERT_EQ(stats->observation.size(), 2u);
  ASSERT_EQ(stats->action.size(), 1u);
  // obs dim 0: {1, 2, 3, 6}: mean 3, population variance (4 + 1 + 0 + 9) / 4 = 3.5
  EXPECT_DOUBLE_EQ(stats->observation[0].mean, 3.0);
  EXPECT_NEAR(stats->observation[0].std, std::sqrt(3.5), 1e-12);
  EXPECT_EQ(stats->observation[0].min, 1.0);
  EXPECT_EQ(stats->observation[0].max, 6.0);
  EXPECT_DOUBLE_EQ(stats->observation[1].mean, 30.0);
  EXPECT_EQ(stats->observation[1].max, 60.0);
  EXPECT_DOUBLE_EQ(stats->action[0].mean, 0.5);
  EXPECT_EQ(stats->action[0].min, -0.5);
  EXPECT_DOUBLE_EQ(stats->reward.mean, 0.75);
  EXPECT_EQ(stats->reward.count, 4);
  EXPECT_DOUBLE_EQ(stats->episode_return.mean, 1.5);
  EXPECT_EQ(stats->episode_return.count, 2);
}

TEST(ScanDatasetTest, EmptyDatasetGivesZeroStatisticsWithOneEntryPerDimension) {
  auto dir = io::TempDirectory::Create("dataset_stats_test_", ::testing::TempDir());
  ASSERT_TRUE(dir.ok());
  const std::string path = dir->File("empty.spirlds");
  auto writer = DatasetWriter::Create(path, TwoByOneHeader());
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE((*writer)->Close().ok());
  StatusOr<DatasetStats> stats = ScanDataset(path);
  ASSERT_TRUE(stats.ok()) << stats.status().ToString();
  EXPECT_EQ(stats->episodes, 0);
  EXPECT_EQ(stats->steps, 0);
  EXPECT_EQ(stats->min_length, 0);
  EXPECT_EQ(stats->success_fraction, 0.0);
  EXPECT_EQ(stats->observation.size(), 2u);
  EXPECT_EQ(stats->observation[0].count, 0);
}

TEST(ScanDatasetTest, ReturnsTheReadersErrorForACorruptFile) {
  auto dir = io::TempDirectory::Create("dataset_stats_test_", ::testing::TempDir());
  ASSERT_TRUE(dir.ok());
  const std::string path = dir->File("d.spirlds");
  auto writer = DatasetWriter::Create(path, TwoByOneHeader());
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE((*writer)->Append(MakeEpisode({1, 10}, {0.5f}, {1}, true)).ok());
  ASSERT_TRUE((*writer)->Close().ok());
  std::ofstream(path, std::ios::binary | std::ios::app) << "junk";
  StatusOr<DatasetStats> stats = ScanDataset(path);
  ASSERT_FALSE(stats.ok());
  EXPECT_EQ(stats.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(stats.status().message(), HasSubstr("truncated record at byte"));
}

}  // namespace
}  // namespace spirl::dataset
