#pragma once
// Side-view pictures of the block-stacking scene with MuJoCo's own renderer (mjr_*) in an
// off-screen EGL context (egl_context.h): frames of simulator states or of observations,
// and filmstrips of frames. Threading: a renderer owns a GL context current on the thread
// that created it; use it from that thread only.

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

// Frame size and camera (looking along -x at the y-z plane; +y to the right).
struct BlockStackRenderOptions {
  int width = 400;
  int height = 220;
  double lookat_z = 0.25;
  double distance = 1.15;   // fits the walls at y = +-0.8 at this aspect ratio
  double elevation = -5.0;  // degrees
};

// Renders one block-stacking model (any block count).
class BlockStackRenderer {
 public:
  // kUnavailable when no off-screen GL context can be made (see EglContext::Create),
  // kInvalidArgument for a bad size or a model without the scene's joints.
  static StatusOr<std::unique_ptr<BlockStackRenderer>> Create(
      const mjModel* model, const BlockStackRenderOptions& options = {});
  ~BlockStackRenderer();

  // The scene in state `data` (of a model with the same layout), with `label` drawn in the
  // top-left corner when not empty.
  RgbImage Render(const mjData& data, const std::string& label = "");
  // The scene an observation describes (layout of block_stack_env.h). Observations carry
  // no block angles, so blocks are drawn upright.
  RgbImage RenderObservation(std::span<const float> obs, const std::string& label = "");
  // The scene with these joint positions (model->nq values, e.g. a copy of mjData::qpos
  // recorded during a rollout).
  RgbImage RenderQpos(std::span<const double> qpos, const std::string& label = "");

 private:
  BlockStackRenderer() = default;

  std::unique_ptr<EglContext> gl_;
  MjModelPtr model_{nullptr, &mj_deleteModel};  // private copy with the off-screen size
  MjDataPtr scratch_{nullptr, &mj_deleteData};  // state built from observations
  BlockStackRenderOptions options_;
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption visual_;
  mjrContext context_;
  bool made_ = false;
  int qpos_y_ = 0, qpos_z_ = 0, qpos_finger_ = 0;
  std::vector<int> block_qpos_;
};

// Frames laid out left to right, top to bottom in `columns` columns with `gap` white pixels
// between them; all frames must have the first one's size.
RgbImage Filmstrip(const std::vector<RgbImage>& frames, int columns, int gap = 4);

}  // namespace spirl::envs
