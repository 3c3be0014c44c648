#include "collect/maze_collector.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "collect/layout_episodes.h"
#include "collect/maze_dataset_meta.h"
#include "common/dataset/dataset_reader.h"
#include "common/dataset/dataset_writer.h"
#include "common/io/temp_dir.h"
#include "envs/builtin_layouts.h"
#include "envs/grid_distance.h"

namespace spirl::collect {
namespace {

MazeCollectOptions SmallOptions() {
  MazeCollectOptions options;
  options.num_episodes = 24;
  options.maze.rows = options.maze.cols = 12;
  options.episodes_per_layout = 4;
  options.max_steps = 300;
  options.min_goal_distance = 4;
  options.max_goal_distance = 12;
  options.seed = 3;
  return options;
}

std::vector<dataset::Episode> Collect(const MazeCollectOptions& options,
                                      MazeCollectSummary* summary = nullptr) {
  std::vector<dataset::Episode> episodes;
  auto result = CollectMazeEpisodes(options, [&](const dataset::Episode& e) {
    episodes.push_back(e);
    return OkStatus();
  });
  SPIRL_CHECK(result.ok(), result.status().ToString());
  if (summary) *summary = *result;
  return episodes;
}

TEST(MazeCollectorTest, KeepsTheRequestedEpisodesWithMatchingShapes) {
  const MazeCollectOptions options = SmallOptions();
  MazeCollectSummary summary;
  const std::vector<dataset::Episode> episodes = Collect(options, &summary);
  const dataset::DatasetHeader header = MazeDatasetHeader(options);
  ASSERT_EQ(episodes.size(), 24u);
  EXPECT_EQ(summary.episodes, 24);
  int64_t steps = 0;
  for (const dataset::Episode& e : episodes) {
    EXPECT_TRUE(dataset::ValidateEpisode(e, header.obs_dim, header.action_dim).ok());
    EXPECT_GT(e.length(), 20);
    EXPECT_LE(e.length(), options.max_steps);
    steps += e.length();
  }
  EXPECT_EQ(summary.steps, steps);
  EXPECT_GE(summary.planner_success_rate(), 0.95);
}

TEST(MazeCollectorTest, OutputDoesNotDependOnTheNumberOfWorkers) {
  MazeCollectOptions one = SmallOptions();
  one.num_workers = 1;
  MazeCollectOptions four = SmallOptions();
  four.num_workers = 4;
  const auto a = Collect(one);
  const auto b = Collect(four);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].layout_id, b[i].layout_id);
    EXPECT_EQ(a[i].seed, b[i].seed);
    EXPECT_EQ(a[i].observations, b[i].observations);
    EXPECT_EQ(a[i].actions, b[i].actions);
  }
}

TEST(MazeCollectorTest, DropsEpisodesOfTwentyStepsOrFewer) {
  MazeCollectOptions options = SmallOptions();
  options.min_goal_distance = 1;
  options.max_goal_distance = 1;  // neighbouring goals: reached in well under 20 steps
  options.num_episodes = 1;
  options.max_steps = 100;
  MazeCollectSummary summary;
  auto result = CollectMazeEpisodes(options, [](const dataset::Episode& e) {
    EXPECT_GT(e.length(), 20);
    return OkStatus();
  });
  ASSERT_TRUE(result.ok());
  EXPECT_GT(result->dropped_short, 0);
}

TEST(MazeCollectorTest, LayoutIdRegeneratesTheEpisodesLayout) {
  const MazeCollectOptions options = SmallOptions();
  const std::vector<dataset::Episode> episodes = Collect(options);
  auto maze = MazeGeneratorFromHeader(MazeDatasetHeader(options));
  ASSERT_TRUE(maze.ok()) << maze.status().ToString();
  EXPECT_EQ(maze->rows, 12);
  const int obs_dim = MazeDatasetHeader(options).obs_dim;
  for (const dataset::Episode& e : episodes) {
    auto layout = CollectedLayout(*maze, e.layout_id);
    ASSERT_TRUE(layout.ok());
    for (int t = 0; t < e.length(); t += 10) {
      const auto obs = e.observation(t, obs_dim);
      EXPECT_FALSE(layout->IsWall(static_cast<int>(std::floor(obs[1])),
                                  static_cast<int>(std::floor(obs[0]))));
    }
  }
}

TEST(MazeCollectorTest, DatasetRoundTripsAndTruncationIsDetectedAfterTheGoodEpisodes) {
  auto dir = io::TempDirectory::Create("spirl_collect_test_");
  ASSERT_TRUE(dir.ok());
  const std::string path = dir->File("maze.spirlds");
  const MazeCollectOptions options = SmallOptions();
  const dataset::DatasetHeader header = MazeDatasetHeader(options);
  auto writer = dataset::DatasetWriter::Create(path, header);
  ASSERT_TRUE(writer.ok()) << writer.status().ToString();
  std::vector<dataset::Episode> written;
  auto summary = CollectMazeEpisodes(options, [&](const dataset::Episode& e) {
    written.push_back(e);
    return (*writer)->Append(e);
  });
  ASSERT_TRUE(summary.ok());
  ASSERT_TRUE((*writer)->Close().ok());

  auto reader = dataset::DatasetReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  EXPECT_EQ((*reader)->header().obs_dim, header.obs_dim);
  EXPECT_EQ((*reader)->header().obs_parts.size(), 4u);
  dataset::Episode episode;
  size_t count = 0;
  while (true) {
    auto more = (*reader)->Next(&episode);
    ASSERT_TRUE(more.ok()) << more.status().ToString();
    if (!*more) break;
    ASSERT_LT(count, written.size());
    EXPECT_EQ(episode.observations, written[count].observations);
    EXPECT_EQ(episode.actions, written[count].actions);
    EXPECT_EQ(episode.layout_id, written[count].layout_id);
    ++count;
  }
  EXPECT_EQ(count, written.size());

  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 100);
  auto truncated = dataset::DatasetReader::Open(path);
  ASSERT_TRUE(truncated.ok());
  size_t good = 0;
  Status error;
  while (true) {
    auto more = (*truncated)->Next(&episode);
    if (!more.ok()) {
      error = more.status();
      break;
    }
    if (!*more) break;
    ++good;
  }
  EXPECT_EQ(error.code(), StatusCode::kDataLoss);
  EXPECT_NE(error.message().find("byte"), std::string::npos) << error.message();
  EXPECT_EQ(good, written.size() - 1);
}

TEST(MazeCollectorTest, CorruptByteIsReportedWithItsOffsetAndEarlierEpisodesStayReadable) {
  auto dir = io::TempDirectory::Create("spirl_collect_test_");
  ASSERT_TRUE(dir.ok());
  const std::string path = dir->File("maze.spirlds");
  const MazeCollectOptions options = SmallOptions();
  auto writer = dataset::DatasetWriter::Create(path, MazeDatasetHeader(options));
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(CollectMazeEpisodes(options, [&](const dataset::Episode& e) {
                return (*writer)->Append(e);
              }).ok());
  ASSERT_TRUE((*writer)->Close().ok());
  // Flip one byte inside the payload of a record near the middle of the file.
  const auto size = std::filesystem::file_size(path);
  {
    std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
    file.seekg(static_cast<std::streamoff>(size / 2));
    char byte = 0;
    file.read(&byte, 1);
    file.seekp(static_cast<std::streamoff>(size / 2));
    byte = static_cast<char>(byte ^ 0x5a);
    file.write(&byte, 1);
  }
  auto reader = dataset::DatasetReader::Open(path);
  ASSERT_TRUE(reader.ok());
  dataset::Episode episode;
  int good = 0;
  Status error;
  while (true) {
    auto more = (*reader)->Next(&episode);
    if (!more.ok()) {
      error = more.status();
      break;
    }
    if (!*more) break;
    ++good;
  }
  EXPECT_EQ(error.code(), StatusCode::kDataLoss);
  EXPECT_NE(error.message().find("byte"), std::string::npos) << error.message();
  EXPECT_GT(good, 5);
  EXPECT_LT(good, 20);
}

TEST(MazeCollectorTest, RejectsInvalidOptions) {
  MazeCollectOptions options = SmallOptions();
  options.num_episodes = 0;
  EXPECT_EQ(ValidateCollectOptions(options).code(), StatusCode::kInvalidArgument);
  options = SmallOptions();
  options.min_goal_distance = 10;
  options.max_goal_distance = 5;
  EXPECT_EQ(CollectMazeEpisodes(options, [](const dataset::Episode&) { return OkStatus(); })
                .status()
                .code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace spirl::collect
