#include "envs/room_maze_generator.h"

#include <gtest/gtest.h>

#include "envs/builtin_layouts.h"
#include "envs/grid_distance.h"
#include "envs/maze_generator.h"

namespace spirl::envs {
namespace {

double InnerWallFraction(const MazeLayout& layout) {
  int walls = 0, cells = 0;
  for (int r = 1; r < layout.rows() - 1; ++r) {
    for (int c = 1; c < layout.cols() - 1; ++c) walls += layout.IsWall(r, c), ++cells;
  }
  return double(walls) / cells;
}

// The longest run of free cells along one row or column: rooms have long open stretches,
// one-cell corridor mazes break every run at a lattice wall within a few cells.
int LongestOpenRun(const MazeLayout& layout) {
  int best = 0;
  for (int r = 0; r < layout.rows(); ++r) {
    for (int c = 0, run = 0; c < layout.cols(); ++c)
      best = std::max(best, run = layout.IsWall(r, c) ? 0 : run + 1);
  }
  for (int c = 0; c < layout.cols(); ++c) {
    for (int r = 0, run = 0; r < layout.rows(); ++r)
      best = std::max(best, run = layout.IsWall(r, c) ? 0 : run + 1);
  }
  return best;
}

TEST(RoomMazeGeneratorTest, MakesConnectedWalledLayoutsNearTheWallCoverageForManySeeds) {
  for (auto [rows, cols] : {std::pair{22, 22}, std::pair{42, 42}, std::pair{12, 30}}) {
    for (uint64_t seed = 0; seed < 40; ++seed) {
      RoomMazeOptions options;
      options.rows = rows;
      options.cols = cols;
      auto layout = GenerateRoomMaze(options, seed);
      ASSERT_TRUE(layout.ok()) << layout.status().ToString();
      ASSERT_EQ(layout->rows(), rows);
      ASSERT_EQ(layout->cols(), cols);
      ASSERT_TRUE(IsConnected(*layout)) << layout->ToText();
      for (int r = 0; r < rows; ++r)
        ASSERT_TRUE(layout->IsWall(r, 0) && layout->IsWall(r, cols - 1));
      for (int c = 0; c < cols; ++c)
        ASSERT_TRUE(layout->IsWall(0, c) && layout->IsWall(rows - 1, c));
      // Placement stops at 25 % wall; sealed pockets filled in add at most 12 % (else redrawn).
      const double fraction = InnerWallFraction(*layout);
      EXPECT_GE(fraction, 0.25) << "seed " << seed;
      EXPECT_LE(fraction, 0.38) << "seed " << seed << "\n" << layout->ToText();
    }
  }
}

TEST(RoomMazeGeneratorTest, SameSeedGivesSameLayoutAndSeedsDiffer) {
  RoomMazeOptions options;
  auto a = GenerateRoomMaze(options, 7), b = GenerateRoomMaze(options, 7),
       c = GenerateRoomMaze(options, 8);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(*a, *b);
  EXPECT_NE(a->ToText(), c->ToText());
}

TEST(RoomMazeGeneratorTest, RoomsAreOpenWhereCorridorMazesAreNot) {
  RoomMazeOptions rooms;
  rooms.rows = rooms.cols = 42;
  MazeGeneratorOptions corridors;
  corridors.rows = corridors.cols = 42;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    EXPECT_GE(LongestOpenRun(*GenerateRoomMaze(rooms, seed)), 15) << "seed " << seed;
    EXPECT_LT(InnerWallFraction(*GenerateMaze(corridors, seed)), 0.6);
    EXPECT_GT(InnerWallFraction(*GenerateMaze(corridors, seed)),
              InnerWallFraction(*GenerateRoomMaze(rooms, seed)));
  }
}

TEST(RoomMazeGeneratorTest, RejectsOptionsOutOfRangeNamingThem) {
  RoomMazeOptions small;
  small.rows = 6;
  EXPECT_NE(GenerateRoomMaze(small, 0).status().message().find("at least"), std::string::npos);
  RoomMazeOptions coverage;
  coverage.wall_coverage = 0.9;
  EXPECT_NE(GenerateRoomMaze(coverage, 0).status().message().find("wall_coverage"),
            std::string::npos);
  RoomMazeOptions fractions;
  fractions.min_wall_fraction = 0.6;
  EXPECT_NE(GenerateRoomMaze(fractions, 0).status().message().find("fraction"), std::string::npos);
}

TEST(RoomMazeGeneratorTest, MixedStyleUsesBothFamiliesDeterministically) {
  MazeGeneratorOptions mixed;
  mixed.style = MazeStyle::kMixed;
  int rooms = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    auto a = GenerateMaze(mixed, seed);
    ASSERT_TRUE(a.ok());
    EXPECT_EQ(*a, *GenerateMaze(mixed, seed));
    rooms += a->name().rfind("rooms", 0) == 0;
  }
  EXPECT_GT(rooms, 8);
  EXPECT_LT(rooms, 32);
}

TEST(RoomMazeGeneratorTest, StartAndGoalArePlacedAtTheRequestedPathDistance) {
  MazeGeneratorOptions options;
  options.rows = options.cols = 42;
  options.style = MazeStyle::kRooms;
  options.start_goal_distance_fraction = 0.75;  // 30 cells
  for (uint64_t seed = 0; seed < 10; ++seed) {
    auto layout = GenerateMaze(options, seed);
    ASSERT_TRUE(layout.ok() && layout->start() && layout->goal());
    const int d = GridDistances(*layout, *layout->start()).At(*layout->goal());
    EXPECT_NEAR(d, 30, 2) << "seed " << seed;
  }
}

TEST(RoomMazeGeneratorTest, TheTargetTaskIsARoomsLayoutAndTheResolverParsesRoomsSpecs) {
  auto target = BuiltinLayout("target40");
  ASSERT_TRUE(target.ok());
  EXPECT_EQ(target->rows(), 42);
  EXPECT_GE(LongestOpenRun(*target), 15);
  EXPECT_NEAR(GridDistances(*target, *target->start()).At(*target->goal()), 40, 2);
  auto spec = ResolveLayout("rooms:22x22:5");
  ASSERT_TRUE(spec.ok());
  EXPECT_EQ(spec->rows(), 22);
  EXPECT_EQ(ResolveLayout("rooms:22x:5").status().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(BuiltinLayout("corridors40").ok());
}

TEST(RoomMazeGeneratorTest, CorridorSpecsPutTheGoalTheInnerSideOfPathAwayRandomSpecsAtTheEnds) {
  for (uint64_t seed : {201, 202, 203}) {
    const std::string tail = "41x41:" + std::to_string(seed);
    auto corridors = ResolveLayout("corridors:" + tail);
    auto random = ResolveLayout("random:" + tail);
    ASSERT_TRUE(corridors.ok() && random.ok());
    EXPECT_EQ(corridors->ToText().size(), random->ToText().size());
    const GridDistances from_start(*corridors, *corridors->start());
    EXPECT_NEAR(from_start.At(*corridors->goal()), 39, 1) << seed;
    // The same walls; "random:" keeps the ends of the longest shortest path (far longer).
    for (int r = 0; r < corridors->rows(); ++r)
      for (int c = 0; c < corridors->cols(); ++c)
        ASSERT_EQ(corridors->IsWall(r, c), random->IsWall(r, c)) << seed << " " << r << " " << c;
    EXPECT_GT(GridDistances(*random, *random->start()).At(*random->goal()), 60) << seed;
  }
}

}  // namespace
}  // namespace spirl::envs
