#include "envs/wall_rays.h"

#include <gtest/gtest.h>

#include <cmath>

namespace spirl::envs {
namespace {

MazeLayout Corridor() {
  // Free cells (1, 1) .. (1, 6); walls all around.
  return *MazeLayout::Parse(
      "########\n"
      "#......#\n"
      "########\n");
}

TEST(WallRayCasterTest, MeasuresAxisAlignedDistancesToWalls) {
  const MazeLayout layout = Corridor();
  // Ball at (x=2.5, y=1.5): east wall at x=7, west wall at x=1, walls at y=1 and y=2.
  EXPECT_NEAR(WallRayCaster::CastOne(layout, 2.5, 1.5, 1, 0, 10.0), 4.5, 1e-12);
  EXPECT_NEAR(WallRayCaster::CastOne(layout, 2.5, 1.5, -1, 0, 10.0), 1.5, 1e-12);
  EXPECT_NEAR(WallRayCaster::CastOne(layout, 2.5, 1.5, 0, 1, 10.0), 0.5, 1e-12);
  EXPECT_NEAR(WallRayCaster::CastOne(layout, 2.5, 1.25, 0, -1, 10.0), 0.25, 1e-12);
}

TEST(WallRayCasterTest, CapsAtTheRangeAndNormalises) {
  const MazeLayout layout = Corridor();
  WallRayCaster caster(4, 3.0);  // +x, +y, -x, -y
  float out[4];
  caster.Cast(layout, 2.5, 1.5, out);
  EXPECT_FLOAT_EQ(out[0], 1.0f);  // 4.5 > range
  EXPECT_FLOAT_EQ(out[1], 0.5f / 3.0f);
  EXPECT_FLOAT_EQ(out[2], 1.5f / 3.0f);
  EXPECT_FLOAT_EQ(out[3], 0.5f / 3.0f);
}

TEST(WallRayCasterTest, DiagonalRayHitsTheFirstWallCell) {
  auto layout = MazeLayout::Parse(
      "#####\n"
      "#...#\n"
      "#...#\n"
      "#...#\n"
      "#####\n");
  ASSERT_TRUE(layout.ok());
  const double s = std::sqrt(0.5);
  // From the centre (2.5, 2.5) along (+1, +1)/sqrt(2) the wall corner at (4, 4) is 1.5*sqrt(2)
  // away.
  EXPECT_NEAR(WallRayCaster::CastOne(*layout, 2.5, 2.5, s, s, 10.0), 1.5 * std::sqrt(2.0), 1e-9);
}

TEST(WallRayCasterTest, ReportsZeroInsideAWall) {
  const MazeLayout layout = Corridor();
  WallRayCaster caster(8, 2.0);
  float out[8];
  caster.Cast(layout, 0.5, 0.5, out);
  for (float v : out) EXPECT_EQ(v, 0.0f);
}

}  // namespace
}  // namespace spirl::envs
