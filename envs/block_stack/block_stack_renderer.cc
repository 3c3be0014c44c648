#include "envs/block_stack/block_stack_renderer.h"

#include <algorithm>
#include <cstring>

#include "env_spec/block_stack/block_stack_mjcf.h"

namespace spirl::envs {

StatusOr<std::unique_ptr<BlockStackRenderer>> BlockStackRenderer::Create(
    const mjModel* model, const BlockStackRenderOptions& options) {
  SPIRL_CHECK(model != nullptr, "BlockStackRenderer needs a model");
  if (options.width < 16 || options.height < 16 || options.width > 4096 || options.height > 4096)
    return InvalidArgumentError("render size must be within 16..4096 pixels");
  const int jy = mj_name2id(model, mjOBJ_JOINT, kGripperJointY);
  const int jz = mj_name2id(model, mjOBJ_JOINT, kGripperJointZ);
  const int jf = mj_name2id(model, mjOBJ_JOINT, kFingerJointLeft);
  if (jy < 0 || jz < 0 || jf < 0) return InvalidArgumentError("not a block_stack model");
  std::unique_ptr<BlockStackRenderer> r(new BlockStackRenderer());
  SPIRL_ASSIGN_OR_RETURN(r->gl_, EglContext::Create());
  r->options_ = options;
  r->model_.reset(mj_copyModel(nullptr, model));
  SPIRL_CHECK(r->model_ != nullptr, "mj_copyModel failed");
  r->model_->vis.global.offwidth = options.width;
  r->model_->vis.global.offheight = options.height;
  // The physics model has no lights; a bright headlight is enough for a side view.
  for (int k = 0; k < 3; ++k) {
    r->model_->vis.headlight.ambient[k] = 0.45f;
    r->model_->vis.headlight.diffuse[k] = 0.65f;
    r->model_->vis.headlight.specular[k] = 0.1f;
  }
  r->scratch_ = MakeMjData(r->model_.get());
  r->qpos_y_ = model->jnt_qposadr[jy];
  r->qpos_z_ = model->jnt_qposadr[jz];
  r->qpos_finger_ = model->jnt_qposadr[jf];
  for (int i = 0;; ++i) {
    const int j = mj_name2id(model, mjOBJ_JOINT, (BlockName(i) + "_y").c_str());
    if (j < 0) break;
    r->block_qpos_.push_back(model->jnt_qposadr[j]);
  }
  mjv_defaultScene(&r->scene_);
  mjv_defaultCamera(&r->camera_);
  mjv_defaultOption(&r->visual_);
  mjr_defaultContext(&r->context_);
  mjv_makeScene(r->model_.get(), &r->scene_, 1000);
  mjr_makeContext(r->model_.get(), &r->context_, mjFONTSCALE_100);
  r->made_ = true;
  if (r->context_.offFBO == 0 || r->context_.offWidth < options.width ||
      r->context_.offHeight < options.height) {
    return UnavailableError("MuJoCo could not make an off-screen framebuffer in the EGL context");
  }
  mjr_setBuffer(mjFB_OFFSCREEN, &r->context_);
  r->camera_.type = mjCAMERA_FREE;
  r->camera_.lookat[0] = 0.0;
  r->camera_.lookat[1] = 0.0;
  r->camera_.lookat[2] = options.lookat_z;
  r->camera_.distance = options.distance;
  r->camera_.azimuth = 180.0;
  r->camera_.elevation = options.elevation;
  return r;
}

BlockStackRenderer::~BlockStackRenderer() {
  if (made_) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
  }
}

RgbImage BlockStackRenderer::Render(const mjData& data, const std::string& label) {
  const mjrRect viewport = {0, 0, options_.width, options_.height};
  mjv_updateScene(model_.get(), const_cast<mjData*>(&data), &visual_, nullptr, &camera_, mjCAT_ALL,
                  &scene_);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  mjr_render(viewport, &scene_, &context_);
  if (!label.empty())
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, label.c_str(), nullptr, &context_);
  RgbImage flipped(options_.width, options_.height);
  mjr_readPixels(flipped.pixels.data(), nullptr, viewport, &context_);
  // OpenGL rows run bottom-up.
  RgbImage image(options_.width, options_.height);
  const size_t row = size_t(options_.width) * 3;
  for (int y = 0; y < options_.height; ++y)
    std::memcpy(image.at(0, y), flipped.at(0, options_.height - 1 - y), row);
  return image;
}

RgbImage BlockStackRenderer::RenderObservation(std::span<const float> obs,
                                               const std::string& label) {
  const int n = static_cast<int>(block_qpos_.size());
  SPIRL_CHECK(obs.size() >= static_cast<size_t>(8 + 3 * n), "observation too short for the model");
  mjData* d = scratch_.get();
  mj_resetData(model_.get(), d);
  d->qpos[qpos_y_] = obs[1];
  d->qpos[qpos_z_] = obs[2];
  const double q = std::clamp((obs[7] - kFingerInnerGap) / 2, 0.0, kFingerTravel);
  d->qpos[qpos_finger_] = d->qpos[qpos_finger_ + 1] = q;
  for (int i = 0; i < n; ++i) {
    d->qpos[block_qpos_[i]] = obs[9 + 3 * i];
    d->qpos[block_qpos_[i] + 1] = obs[10 + 3 * i];
    d->qpos[block_qpos_[i] + 2] = 0.0;
  }
  mj_kinematics(model_.get(), d);
  return Render(*d, label);
}

RgbImage BlockStackRenderer::RenderQpos(std::span<const double> qpos, const std::string& label) {
  SPIRL_CHECK(qpos.size() == static_cast<size_t>(model_->nq), "RenderQpos needs nq values");
  mjData* d = scratch_.get();
  mj_resetData(model_.get(), d);
  std::copy(qpos.begin(), qpos.end(), d->qpos);
  mj_kinematics(model_.get(), d);
  return Render(*d, label);
}

RgbImage Filmstrip(const std::vector<RgbImage>& frames, int columns, int gap) {
  if (frames.empty()) return RgbImage();
  columns = std::clamp(columns, 1, static_cast<int>(frames.size()));
  const int rows = (static_cast<int>(frames.size()) + columns - 1) / columns;
  const int w = frames[0].width, h = frames[0].height;
  RgbImage strip(columns * w + (columns - 1) * gap, rows * h + (rows - 1) * gap);
  for (size_t k = 0; k < frames.size(); ++k) {
    SPIRL_CHECK(frames[k].width == w && frames[k].height == h, "filmstrip frames differ in size");
    Blit(frames[k], static_cast<int>(k % columns) * (w + gap),
         static_cast<int>(k / columns) * (h + gap), &strip);
  }
  return strip;
}

}  // namespace spirl::envs
