#include "collect/collect_pipeline.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/dataset/dataset_reader.h"
#include "common/dataset/dataset_writer.h"
#include "common/io/temp_dir.h"

namespace spirl::collect {
namespace {

MazeCollectOptions TinyMaze() {
  MazeCollectOptions options;
  options.num_episodes = 8;
  options.maze.rows = options.maze.cols = 10;
  options.episodes_per_layout = 4;
  options.max_steps = 200;
  options.min_goal_distance = 3;
  options.max_goal_distance = 8;
  options.seed = 4;
  return options;
}

TEST(CollectPipelineTest, WritesTheDatasetIntoANewDirectoryAndSummarisesIt) {
  auto dir = io::TempDirectory::Create("spirl_pipeline_");
  ASSERT_TRUE(dir.ok());
  const std::string out = dir->File("made/here/maze.spirlds");
  CollectPipeline pipeline(out, /*progress=*/false);
  auto summary = pipeline.RunMaze(TinyMaze());
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  const uint64_t size = std::filesystem::file_size(out);
  EXPECT_EQ(summary->rfind("{\"out\":\"" + out + "\",\"episodes\":8,", 0), 0u) << *summary;
  EXPECT_NE(summary->find(",\"bytes\":" + std::to_string(size) + ","), std::string::npos)
      << *summary;
  EXPECT_FALSE(std::filesystem::exists(out + dataset::kPartialSuffix));

  auto reader = dataset::DatasetReader::Open(out);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  EXPECT_EQ((*reader)->header().domain, "maze");
  dataset::Episode episode;
  int episodes = 0;
  while (true) {
    auto more = (*reader)->Next(&episode);
    ASSERT_TRUE(more.ok()) << more.status().ToString();
    if (!*more) break;
    ++episodes;
  }
  EXPECT_EQ(episodes, 8);
}

TEST(CollectPipelineTest, AFileThatCannotBeCreatedIsReportedAndNothingIsCollected) {
  auto dir = io::TempDirectory::Create("spirl_pipeline_");
  ASSERT_TRUE(dir.ok());
  std::ofstream(dir->File("plain_file")) << "not a directory";
  CollectPipeline pipeline(dir->File("plain_file/maze.spirlds"), /*progress=*/false);
  auto summary = pipeline.RunMaze(TinyMaze());
  ASSERT_FALSE(summary.ok());
  EXPECT_NE(summary.status().ToString().find("plain_file/maze.spirlds"), std::string::npos)
      << summary.status().ToString();
}

}  // namespace
}  // namespace spirl::collect
