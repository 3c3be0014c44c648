#include "envs/kitchen/kitchen_renderer.h"

#include <algorithm>
#include <cstring>

#include "env_spec/kitchen/kitchen_mjcf.h"

namespace spirl::envs {

StatusOr<std::unique_ptr<KitchenRenderer>> KitchenRenderer::Create(
    const mjModel* model, const KitchenRenderOptions& options) {
  SPIRL_CHECK(model != nullptr, "KitchenRenderer needs a model");
  if (options.width < 16 || options.height < 16 || options.width > 4096 || options.height > 4096)
    return InvalidArgumentError("render size must be within 16..4096 pixels");
  const char* names[8] = {kitchen::kEeJointX,        kitchen::kEeJointY,   kitchen::kEeJointZ,
                          kitchen::kFingerJointLeft, kitchen::kDoorJoint,  kitchen::kKettleJoint,
                          kitchen::kKnobJoint,       kitchen::kSwitchJoint};
  int qpos[8];
  for (int k = 0; k < 8; ++k) {
    const int j = mj_name2id(model, mjOBJ_JOINT, names[k]);
    if (j < 0) return InvalidArgumentError("not a kitchen model");
    qpos[k] = model->jnt_qposadr[j];
  }
  std::unique_ptr<KitchenRenderer> r(new KitchenRenderer());
  SPIRL_ASSIGN_OR_RETURN(r->gl_, EglContext::Create());
  r->options_ = options;
  r->model_.reset(mj_copyModel(nullptr, model));
  SPIRL_CHECK(r->model_ != nullptr, "mj_copyModel failed");
  r->model_->vis.global.offwidth = options.width;
  r->model_->vis.global.offheight = options.height;
  // The physics model has no lights; a bright headlight is enough.
  for (int k = 0; k < 3; ++k) {
    r->model_->vis.headlight.ambient[k] = 0.45f;
    r->model_->vis.headlight.diffuse[k] = 0.6f;
    r->model_->vis.headlight.specular[k] = 0.1f;
  }
  r->scratch_ = MakeMjData(r->model_.get());
  for (int k = 0; k < 3; ++k) r->ee_qpos_[k] = qpos[k];
  r->finger_qpos_ = qpos[3];
  r->door_qpos_ = qpos[4];
  r->kettle_qpos_ = qpos[5];
  r->knob_qpos_ = qpos[6];
  r->switch_qpos_ = qpos[7];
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
  r->camera_.lookat[0] = options.lookat_x;
  r->camera_.lookat[1] = options.lookat_y;
  r->camera_.lookat[2] = options.lookat_z;
  r->camera_.distance = options.distance;
  r->camera_.azimuth = options.azimuth;
  r->camera_.elevation = options.elevation;
  return r;
}

KitchenRenderer::~KitchenRenderer() {
  if (made_) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
  }
}

RgbImage KitchenRenderer::Render(const mjData& data, const std::string& label) {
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

RgbImage KitchenRenderer::RenderObservation(std::span<const float> obs, const std::string& label) {
  SPIRL_CHECK(obs.size() >= 27u, "observation too short for the kitchen");
  mjData* d = scratch_.get();
  mj_resetData(model_.get(), d);
  for (int k = 0; k < 3; ++k) d->qpos[ee_qpos_[k]] = obs[k];
  const double q = std::clamp((obs[6] - kitchen::kFingerInnerGap) / 2, 0.0, kitchen::kFingerTravel);
  d->qpos[finger_qpos_] = d->qpos[finger_qpos_ + 1] = q;
  d->qpos[door_qpos_] = obs[8];
  for (int i = 0; i < 7; ++i) d->qpos[kettle_qpos_ + i] = obs[10 + i];
  d->qpos[knob_qpos_] = obs[23];
  d->qpos[switch_qpos_] = obs[25];
  mj_kinematics(model_.get(), d);
  return Render(*d, label);
}

RgbImage KitchenRenderer::RenderQpos(std::span<const double> qpos, const std::string& label) {
  SPIRL_CHECK(qpos.size() == static_cast<size_t>(model_->nq), "RenderQpos needs nq values");
  mjData* d = scratch_.get();
  mj_resetData(model_.get(), d);
  std::copy(qpos.begin(), qpos.end(), d->qpos);
  mj_kinematics(model_.get(), d);
  return Render(*d, label);
}

RgbImage KitchenFilmstrip(const std::vector<RgbImage>& frames, int columns, int gap) {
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
