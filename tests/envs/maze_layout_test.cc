#include "env_spec/maze_layout.h"

#include <gtest/gtest.h>

#include "common/io/atomic_file.h"
#include "common/io/temp_dir.h"
#include "envs/builtin_layouts.h"
#include "envs/grid_distance.h"

namespace spirl::envs {
namespace {

TEST(MazeLayoutTest, ParsesWallsFreeCellsStartAndGoal) {
  auto layout = MazeLayout::Parse("####\n#S.#\n#.G#\n####\n");
  ASSERT_TRUE(layout.ok()) << layout.status().ToString();
  EXPECT_EQ(layout->rows(), 4);
  EXPECT_EQ(layout->cols(), 4);
  EXPECT_TRUE(layout->IsWall(0, 0));
  EXPECT_FALSE(layout->IsWall(1, 2));
  EXPECT_EQ(*layout->start(), (GridCell{1, 1}));
  EXPECT_EQ(*layout->goal(), (GridCell{2, 2}));
  EXPECT_EQ(layout->CountFree(), 4);
}

TEST(MazeLayoutTest, TreatsCellsOutsideTheGridAsWalls) {
  auto layout = MazeLayout::Parse("..\n..\n");
  ASSERT_TRUE(layout.ok());
  EXPECT_TRUE(layout->IsWall(-1, 0));
  EXPECT_TRUE(layout->IsWall(0, 2));
  EXPECT_FALSE(layout->IsWall(1, 1));
}

TEST(MazeLayoutTest, RoundTripsThroughText) {
  const std::string text = "#####\n#S..#\n#.#G#\n#####\n";
  auto layout = MazeLayout::Parse(text);
  ASSERT_TRUE(layout.ok());
  EXPECT_EQ(layout->ToText(), text);
  auto again = MazeLayout::Parse(layout->ToText());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, *layout);
}

TEST(MazeLayoutTest, AcceptsWindowsLineEndingsAndTrailingBlankLines) {
  auto layout = MazeLayout::Parse("###\r\n#S#\r\n###\r\n\r\n\n");
  ASSERT_TRUE(layout.ok()) << layout.status().ToString();
  EXPECT_EQ(layout->rows(), 3);
  EXPECT_EQ(layout->cols(), 3);
}

TEST(MazeLayoutTest, RejectsUnknownCharacterWithLineAndColumn) {
  auto layout = MazeLayout::Parse("####\n#.x#\n####\n", "tiny.maze");
  ASSERT_FALSE(layout.ok());
  EXPECT_EQ(layout.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(layout.status().message().find("tiny.maze:2:3:"), std::string::npos)
      << layout.status().message();
  EXPECT_NE(layout.status().message().find("'x'"), std::string::npos);
}

TEST(MazeLayoutTest, RejectsRaggedRowWithLineAndColumn) {
  auto layout = MazeLayout::Parse("####\n#.#\n####\n", "ragged");
  ASSERT_FALSE(layout.ok());
  EXPECT_NE(layout.status().message().find("ragged:2:4:"), std::string::npos)
      << layout.status().message();
}

TEST(MazeLayoutTest, RejectsSecondStartAndSecondGoal) {
  auto two_starts = MazeLayout::Parse("#S#\n#S#\n");
  ASSERT_FALSE(two_starts.ok());
  EXPECT_NE(two_starts.status().message().find(":2:2:"), std::string::npos);
  auto two_goals = MazeLayout::Parse("G.G\n");
  ASSERT_FALSE(two_goals.ok());
  EXPECT_NE(two_goals.status().message().find(":1:3:"), std::string::npos);
}

TEST(MazeLayoutTest, RejectsEmptyAndAllWallLayouts) {
  EXPECT_FALSE(MazeLayout::Parse("").ok());
  EXPECT_FALSE(MazeLayout::Parse("\n\n").ok());
  EXPECT_FALSE(MazeLayout::Parse("###\n###\n").ok());
}

TEST(MazeLayoutTest, LoadsAFileAndNamesItInErrors) {
  auto dir = io::TempDirectory::Create("spirl_layout_test_");
  ASSERT_TRUE(dir.ok());
  const std::string good = dir->File("good.maze"), bad = dir->File("bad.maze");
  ASSERT_TRUE(io::WriteFileAtomically(good, "####\n#SG#\n####\n").ok());
  ASSERT_TRUE(io::WriteFileAtomically(bad, "####\n#SG#\n##?#\n").ok());
  auto layout = MazeLayout::Load(good);
  ASSERT_TRUE(layout.ok()) << layout.status().ToString();
  EXPECT_EQ(*layout->goal(), (GridCell{1, 2}));
  auto rejected = MazeLayout::Load(bad);
  ASSERT_FALSE(rejected.ok());
  EXPECT_NE(rejected.status().message().find(bad + ":3:3:"), std::string::npos)
      << rejected.status().message();
}

TEST(MazeLayoutTest, LoadReportsAMissingFileAsNotFound) {
  auto layout = MazeLayout::Load("/nonexistent/dir/layout.maze");
  ASSERT_FALSE(layout.ok());
  EXPECT_EQ(layout.status().code(), StatusCode::kNotFound);
}

TEST(BuiltinLayoutsTest, EveryBuiltinLayoutIsConnectedWithStartAndGoal) {
  for (const std::string& name : BuiltinLayoutNames()) {
    auto layout = BuiltinLayout(name);
    ASSERT_TRUE(layout.ok()) << name << ": " << layout.status().ToString();
    EXPECT_TRUE(IsConnected(*layout)) << name;
    ASSERT_TRUE(layout->start() && layout->goal()) << name;
    EXPECT_NE(*layout->start(), *layout->goal()) << name;
  }
}

TEST(BuiltinLayoutsTest, TargetIsFortyByFortyInsideItsWallWithStartAndGoalFarApart) {
  auto layout = BuiltinLayout("target40");
  ASSERT_TRUE(layout.ok());
  EXPECT_EQ(layout->rows(), 42);
  EXPECT_EQ(layout->cols(), 42);
  const int path = GridDistances(*layout, *layout->start()).At(*layout->goal());
  EXPECT_GE(path, 38);  // beyond the dataset's start-goal distances (6..25 cells)

  auto corridors = BuiltinLayout("corridors40");
  ASSERT_TRUE(corridors.ok());
  EXPECT_EQ(corridors->rows(), 40);
  EXPECT_GE(GridDistances(*corridors, *corridors->start()).At(*corridors->goal()), 80);
}

TEST(BuiltinLayoutsTest, ResolvesNamesRandomSpecsAndRejectsUnknownNames) {
  EXPECT_TRUE(ResolveLayout("demo").ok());
  auto random = ResolveLayout("random:12x15:3");
  ASSERT_TRUE(random.ok()) << random.status().ToString();
  EXPECT_EQ(random->rows(), 12);
  EXPECT_EQ(random->cols(), 15);
  EXPECT_FALSE(ResolveLayout("random:12x:3").ok());
  EXPECT_EQ(ResolveLayout("no-such-layout-file.maze").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(BuiltinLayout("nope").status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace spirl::envs
