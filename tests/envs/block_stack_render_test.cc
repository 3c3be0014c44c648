// Block-stacking pictures: PNG encoding, and MuJoCo's off-screen renderer in an EGL context
// (skipped, with the reason, where no off-screen GL context can be made).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "envs/block_stack/block_stack_env.h"
#include "envs/block_stack/block_stack_renderer.h"

namespace spirl::envs {
namespace {

uint32_t ReadU32(const std::string& s, size_t at) {
  return (uint32_t(uint8_t(s[at])) << 24) | (uint32_t(uint8_t(s[at + 1])) << 16) |
         (uint32_t(uint8_t(s[at + 2])) << 8) | uint32_t(uint8_t(s[at + 3]));
}

TEST(BlockStackRenderTest, PngHasTheSignatureTheSizeAndAnEndChunk) {
  RgbImage image(37, 11, 200);
  image.at(3, 4)[0] = 255;
  const std::string png = EncodePng(image);
  ASSERT_GT(png.size(), 8u + 25u + 12u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  EXPECT_EQ(ReadU32(png, 16), 37u);
  EXPECT_EQ(ReadU32(png, 20), 11u);
  EXPECT_EQ(png.substr(png.size() - 8, 4), "IEND");
  EXPECT_FALSE(WritePng("/nonexistent-dir/x.png", RgbImage()).ok());
}

TEST(BlockStackRenderTest, FilmstripPlacesFramesInRowsAndColumns) {
  std::vector<RgbImage> frames;
  for (int k = 0; k < 5; ++k) frames.emplace_back(10, 6, static_cast<uint8_t>(40 * k));
  const RgbImage strip = Filmstrip(frames, 3, 2);
  EXPECT_EQ(strip.width, 3 * 10 + 2 * 2);
  EXPECT_EQ(strip.height, 2 * 6 + 2);
  EXPECT_EQ(strip.at(0, 0)[0], 0);
  EXPECT_EQ(strip.at(12, 0)[0], 40);   // second frame
  EXPECT_EQ(strip.at(12, 8)[0], 160);  // fifth frame: second row, second column
  EXPECT_EQ(strip.at(10, 0)[0], 255);  // the white gap
}

double MeanAbsDifference(const RgbImage& a, const RgbImage& b) {
  double sum = 0;
  for (size_t k = 0; k < a.pixels.size(); ++k) sum += std::abs(int(a.pixels[k]) - int(b.pixels[k]));
  return sum / a.pixels.size();
}

// Strongly coloured pixels (blocks; the table and walls are greyish) in the column x0..x1.
int BlockPixels(const RgbImage& image, int x0, int x1) {
  int count = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = x0; x < x1; ++x) {
      const uint8_t* p = image.at(x, y);
      const int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
      count += hi - lo > 80;
    }
  }
  return count;
}

TEST(BlockStackRenderTest, RendersATowerAboveTheRowAndObservationsLikeStates) {
  auto env = BlockStackEnv::Create({}).value();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  auto renderer = BlockStackRenderer::Create(env->model());
  if (!renderer.ok()) {
    GTEST_SKIP() << "no off-screen GL here: " << renderer.status().ToString();
  }
  env->PlaceGripper(0.5, 0.5, 0.094);  // out of the centre column
  const RgbImage row = (*renderer)->Render(*env->data());
  ASSERT_EQ(row.width, 400);
  ASSERT_EQ(row.height, 220);
  env->PlaceBlock(0, 0.0, 0.075);  // onto block 5 at y = 0, the picture's centre column
  env->PlaceBlock(1, 0.0, 0.125);
  const RgbImage tower = (*renderer)->Render(*env->data());
  const int centre0 = 400 / 2 - 15, centre1 = 400 / 2 + 15;
  EXPECT_GT(BlockPixels(row, centre0, centre1), 20) << "block 5 is visible";
  EXPECT_GT(BlockPixels(tower, centre0, centre1), 2.5 * BlockPixels(row, centre0, centre1))
      << "three blocks stacked in the centre";
  env->WriteObservation(obs);
  EXPECT_LT(MeanAbsDifference((*renderer)->RenderObservation(obs), tower), 0.5);
  std::vector<double> qpos(env->data()->qpos, env->data()->qpos + env->model()->nq);
  EXPECT_LT(MeanAbsDifference((*renderer)->RenderQpos(qpos), tower), 0.5);
  if (const char* dir = std::getenv("SPIRL_TEST_PICTURES")) {
    EXPECT_TRUE(
        WritePng(std::string(dir) + "/block_stack_tower.png", Filmstrip({row, tower}, 2)).ok());
  }
}

}  // namespace
}  // namespace spirl::envs
