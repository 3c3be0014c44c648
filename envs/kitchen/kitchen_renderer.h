#pragma once
// Pictures of the kitchen scene with MuJoCo's own renderer (mjr_*) in an off-screen EGL
// context (block_stack/egl_context.h): frames of simulator states or of observations, and
// filmstrips of frames. Threading: a renderer owns a GL context current on the thread that
// created it; use it from that thread only.

#include <mujoco/mujoco.h>

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/status.h"
#include "envs/block_stack/egl_context.h"
#include "envs/block_stack/png_image.h"
#include "envs/mujoco_handles.h"

namespace spirl::envs {

// Frame size and camera: a three-quarter view from the front (-y) and above.
struct KitchenRenderOptions {
  int width = 360;
  int height = 270;
  double lookat_x = 0.0, lookat_y = 0.0, lookat_z = 0.05;
  double distance = 1.05;
  double azimuth = 90.0;     // degrees; 90 looks along +y
  double elevation = -42.0;  // degrees
};

// Renders the kitchen model.
class KitchenRenderer {
 public:
  // kUnavailable when no off-screen GL context can be made (see EglContext::Create),
  // kInvalidArgument for a bad size or a model without the kitchen's joints.
  static StatusOr<std::unique_ptr<KitchenRenderer>> Create(
      const mjModel* model, const KitchenRenderOptions& options = {});
  ~KitchenRenderer();

  // The scene in state `data` (of the same model), with `label` in the top-left corner when
  // not empty.
  RgbImage Render(const mjData& data, const std::string& label = "");
  // The scene an observation describes (layout of kitchen_env.h; it holds every joint).
  RgbImage RenderObservation(std::span<const float> obs, const std::string& label = "");
  // The scene with these joint positions (model->nq values, e.g. a copy of mjData::qpos).
  RgbImage RenderQpos(std::span<const double> qpos, const std::string& label = "");

 private:
  KitchenRenderer() = default;

  std::unique_ptr<EglContext> gl_;
  MjModelPtr model_{nullptr, &mj_deleteModel};  // private copy with the off-screen size
  MjDataPtr scratch_{nullptr, &mj_deleteData};  // state built from observations
  KitchenRenderOptions options_;
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption visual_;
  mjrContext context_;
  bool made_ = false;
  int ee_qpos_[3] = {0, 0, 0};
  int finger_qpos_ = 0, door_qpos_ = 0, kettle_qpos_ = 0, knob_qpos_ = 0, switch_qpos_ = 0;
};

// Frames laid out left to right, top to bottom in `columns` columns with `gap` white pixels
// between them; all frames must have the first one's size.
RgbImage KitchenFilmstrip(const std::vector<RgbImage>& frames, int columns, int gap = 4);

}  // namespace spirl::envs
