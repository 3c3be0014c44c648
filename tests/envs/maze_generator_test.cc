#include "envs/maze_generator.h"

#include <gtest/gtest.h>

#include "envs/grid_distance.h"

namespace spirl::envs {
namespace {

bool BorderIsWall(const MazeLayout& layout) {
  for (int r = 0; r < layout.rows(); ++r) {
    if (!layout.IsWall(r, 0) || !layout.IsWall(r, layout.cols() - 1)) return false;
  }
  for (int c = 0; c < layout.cols(); ++c) {
    if (!layout.IsWall(0, c) || !layout.IsWall(layout.rows() - 1, c)) return false;
  }
  return true;
}

TEST(MazeGeneratorTest, ProducesConnectedMazesOfTheRequestedSizeForManySeeds) {
  const std::pair<int, int> sizes[] = {{20, 20}, {40, 40}, {21, 21}, {3, 3}, {7, 12}, {15, 4}};
  for (auto [rows, cols] : sizes) {
    for (uint64_t seed = 0; seed < 60; ++seed) {
      MazeGeneratorOptions options;
      options.rows = rows;
      options.cols = cols;
      auto layout = GenerateMaze(options, seed);
      ASSERT_TRUE(layout.ok()) << layout.status().ToString();
      ASSERT_EQ(layout->rows(), rows);
      ASSERT_EQ(layout->cols(), cols);
      ASSERT_TRUE(IsConnected(*layout)) << rows << "x" << cols << " seed " << seed << "\n"
                                        << layout->ToText();
      ASSERT_TRUE(BorderIsWall(*layout)) << layout->ToText();
      ASSERT_TRUE(layout->start() && layout->goal());
    }
  }
}

TEST(MazeGeneratorTest, SameSeedGivesSameLayoutAndSeedsDiffer) {
  MazeGeneratorOptions options;
  auto a = GenerateMaze(options, 42);
  auto b = GenerateMaze(options, 42);
  auto c = GenerateMaze(options, 43);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(*a, *b);
  EXPECT_NE(a->ToText(), c->ToText());
}

TEST(MazeGeneratorTest, LoopsMakeTheMazeMoreThanATree) {
  // A tree over F free cells has exactly F - 1 adjacencies; loops add more.
  auto count_edges = [](const MazeLayout& layout) {
    int edges = 0;
    for (int r = 0; r < layout.rows(); ++r) {
      for (int c = 0; c < layout.cols(); ++c) {
        if (layout.IsWall(r, c)) continue;
        edges += !layout.IsWall(r + 1, c);
        edges += !layout.IsWall(r, c + 1);
      }
    }
    return edges;
  };
  MazeGeneratorOptions tree;
  tree.rows = tree.cols = 21;
  tree.loop_probability = 0.0;
  auto pure = GenerateMaze(tree, 5);
  ASSERT_TRUE(pure.ok());
  EXPECT_EQ(count_edges(*pure), pure->CountFree() - 1);
  MazeGeneratorOptions loopy = tree;
  loopy.loop_probability = 0.2;
  auto with_loops = GenerateMaze(loopy, 5);
  ASSERT_TRUE(with_loops.ok());
  EXPECT_GT(count_edges(*with_loops), with_loops->CountFree() - 1);
}

TEST(MazeGeneratorTest, PlacesStartAndGoalFarApart) {
  MazeGeneratorOptions options;
  auto layout = GenerateMaze(options, 9);
  ASSERT_TRUE(layout.ok());
  const GridDistances from_start(*layout, *layout->start());
  // The goal is the farthest cell from the start.
  EXPECT_EQ(from_start.At(*layout->goal()), from_start.At(from_start.Farthest()));
  EXPECT_GE(from_start.At(*layout->goal()), 30);
}

TEST(MazeGeneratorTest, RejectsTooSmallSizesAndBadProbabilities) {
  MazeGeneratorOptions options;
  options.rows = 2;
  EXPECT_EQ(GenerateMaze(options, 0).status().code(), StatusCode::kInvalidArgument);
  options.rows = 10;
  options.loop_probability = 1.5;
  EXPECT_EQ(GenerateMaze(options, 0).status().code(), StatusCode::kInvalidArgument);
}

TEST(GridDistancesTest, FindsShortestPathsAndMarksUnreachableCells) {
  auto layout = MazeLayout::Parse(
      "#######\n"
      "#S...##\n"
      "###.#.#\n"
      "#G..###\n"
      "#######\n");
  ASSERT_TRUE(layout.ok());
  const GridDistances distances(*layout, *layout->start());
  EXPECT_EQ(distances.At(*layout->goal()), 6);
  EXPECT_EQ(distances.At({2, 5}), GridDistances::kUnreachable);
  EXPECT_EQ(distances.At({0, 0}), GridDistances::kUnreachable);
  const std::vector<GridCell> path = distances.PathTo(*layout->goal());
  ASSERT_EQ(path.size(), 7u);
  EXPECT_EQ(path.front(), *layout->start());
  EXPECT_EQ(path.back(), *layout->goal());
  for (size_t i = 1; i < path.size(); ++i) {
    EXPECT_EQ(std::abs(path[i].row - path[i - 1].row) + std::abs(path[i].col - path[i - 1].col), 1);
  }
  EXPECT_FALSE(IsConnected(*layout));
}

}  // namespace
}  // namespace spirl::envs
