// The tower tests of the planar block scene (envs/block_stack/tower_metrics.h) as pure
// functions of block centres: support as the reference's stacked_on_loose (less than a block
// apart sideways, dz in (0.5, 1.0625) sizes), the counted height, and "above".

#include "envs/block_stack/tower_metrics.h"

#include <gtest/gtest.h>

#include <vector>

namespace spirl::envs {
namespace {

constexpr double kSize = 0.05;

// A base block on the table at y and `placed` blocks on it, each offset sideways by `dy`.
std::vector<BlockCentre> Tower(double y, int placed, double dy = 0.0) {
  std::vector<BlockCentre> blocks = {{y, kSize / 2}};
  for (int i = 1; i <= placed; ++i) blocks.push_back({y + i * dy, kSize / 2 + i * kSize});
  return blocks;
}

TEST(TowerMetricsTest, ABaseWithNPlacedBlocksIsNBlocksHighAndCountsNWhenTheyWereGrasped) {
  const TowerTolerances t;
  for (int n = 1; n <= 4; ++n) {
    SCOPED_TRACE(n);
    const TowerState s = ComputeTowerState(Tower(0.0, n), t);
    for (bool supported : s.supported) EXPECT_TRUE(supported);
    EXPECT_NEAR(s.tower_height, n * kSize, 1e-9);
    EXPECT_EQ(s.stacked_blocks, n);
    std::vector<bool> grasped(n + 1, true);
    grasped[0] = false;  // the base stays where it was
    EXPECT_NEAR(CountedTowerHeight(s, grasped) / kSize, n, 1e-9);
    // Nothing grasped (a heap pushed together, or blocks put there): nothing counts.
    EXPECT_EQ(CountedTowerHeight(s, std::vector<bool>(n + 1, false)), 0.0);
  }
}

TEST(TowerMetricsTest, OnlyTheHighestCountedBlockSetsTheHeightWhateverHoldsItUp) {
  const TowerState s = ComputeTowerState(Tower(0.0, 3), TowerTolerances{});
  // Only block 2 (two sizes up) was grasped; blocks 1 and 0 under it were not: the reference
  // counts a grasped block's height whenever it is supported, by anything.
  EXPECT_NEAR(CountedTowerHeight(s, {false, false, true, false}), 2 * kSize, 1e-9);
}

TEST(TowerMetricsTest, SupportAllowsUpToABlockSidewaysAndASmallGap) {
  const TowerTolerances t;
  // 0.9 sizes sideways still rests (the reference's loose test), 1.1 does not.
  EXPECT_TRUE(ComputeTowerState(Tower(0.0, 1, 0.9 * kSize), t).supported[1]);
  EXPECT_FALSE(ComputeTowerState(Tower(0.0, 1, 1.1 * kSize), t).supported[1]);
  // A block held 3 mm above the one below (dz 1.06 sizes) rests; held 5 mm above, it does not.
  std::vector<BlockCentre> b = {{0.0, kSize / 2}, {0.0, kSize / 2 + kSize + 0.003}};
  EXPECT_TRUE(ComputeTowerState(b, t).supported[1]);
  b[1].z = kSize / 2 + kSize + 0.005;
  const TowerState held = ComputeTowerState(b, t);
  EXPECT_FALSE(held.supported[1]);
  EXPECT_TRUE(held.lifted[1]);
  EXPECT_EQ(CountedTowerHeight(held, {true, true}), 0.0);  // in the air: no tower
}

TEST(TowerMetricsTest, AboveNeedsHalfABlockSidewaysAndAlmostAFullBlockUp) {
  const TowerTolerances t;
  EXPECT_TRUE(ComputeTowerState(Tower(0.0, 1, 0.4 * kSize), t).above[1]);
  EXPECT_FALSE(ComputeTowerState(Tower(0.0, 1, 0.6 * kSize), t).above[1]);
  EXPECT_FALSE(ComputeTowerState(Tower(0.0, 1), t).above[0]);  // the base is not lifted
}

}  // namespace
}  // namespace spirl::envs
