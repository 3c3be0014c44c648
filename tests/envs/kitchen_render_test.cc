// Kitchen pictures: MuJoCo's off-screen renderer in an EGL context (skipped, with the
// reason, where no off-screen GL context can be made) shows the scene's state, and
// observations render like the states they came from.
#include <gtest/gtest.h>

#include <cstdlib>
#include <vector>

#include "envs/kitchen/kitchen_env.h"
#include "envs/kitchen/kitchen_renderer.h"

namespace spirl::envs {
namespace {

double MeanAbsDifference(const RgbImage& a, const RgbImage& b) {
  double sum = 0;
  for (size_t k = 0; k < a.pixels.size(); ++k) sum += std::abs(int(a.pixels[k]) - int(b.pixels[k]));
  return sum / a.pixels.size();
}

// Pixels of the kettle's red (strong red, little green and blue).
int RedPixels(const RgbImage& image) {
  int count = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const uint8_t* p = image.at(x, y);
      count += p[0] > 150 && p[1] < 110 && p[2] < 110;
    }
  }
  return count;
}

TEST(KitchenRenderTest, TheKettleIsVisibleAndObservationsRenderLikeStates) {
  auto env = KitchenEnv::Create().value();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  auto renderer = KitchenRenderer::Create(env->model());
  if (!renderer.ok()) {
    GTEST_SKIP() << "no off-screen GL here: " << renderer.status().ToString();
  }
  const RgbImage start = (*renderer)->Render(*env->data());
  ASSERT_EQ(start.width, 360);
  ASSERT_EQ(start.height, 270);
  EXPECT_GT(RedPixels(start), 200) << "the red kettle is in view";
  env->PlaceKettle(0.0, 0.0, 0.9);  // lifted far above the counter, out of the picture
  const RgbImage lifted = (*renderer)->Render(*env->data());
  EXPECT_LT(RedPixels(lifted), RedPixels(start) / 4);
  env->PlaceKettle(kitchen::kBurnerX, kitchen::kBurnerY);
  env->SetDoorAngle(1.0);
  env->SetKnobAngle(1.0);
  env->SetSwitchPosition(0.07);
  env->PlaceEndEffector(0.2, -0.1, 0.25, 0.02);
  const RgbImage done = (*renderer)->Render(*env->data());
  EXPECT_GT(MeanAbsDifference(done, start), 1.0) << "the scene changed";
  env->WriteObservation(obs);
  EXPECT_LT(MeanAbsDifference((*renderer)->RenderObservation(obs), done), 0.5);
  std::vector<double> qpos(env->data()->qpos, env->data()->qpos + env->model()->nq);
  EXPECT_LT(MeanAbsDifference((*renderer)->RenderQpos(qpos), done), 0.5);
  const RgbImage strip = KitchenFilmstrip({start, done}, 2, 4);
  EXPECT_EQ(strip.width, 2 * 360 + 4);
  EXPECT_EQ(strip.height, 270);
  if (const char* dir = std::getenv("SPIRL_TEST_PICTURES")) {
    EXPECT_TRUE(WritePng(std::string(dir) + "/kitchen_states.png", strip).ok());
  }
}

}  // namespace
}  // namespace spirl::envs
