#include "envs/kitchen/kitchen_env.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "envs/seeding.h"

namespace spirl::envs {
namespace {

using kitchen::Subtask;

constexpr double kGravity = 9.81;
// m/s or rad/s: far beyond anything the servos cause (the end effector tops out near
// 1 m/s, a knocked knob spins at a few rad/s); faster means a blown-up simulation.
constexpr double kMaxSpeed = 100.0;

int JointId(const mjModel* m, const char* name) {
  const int id = mj_name2id(m, mjOBJ_JOINT, name);
  SPIRL_CHECK(id >= 0, std::string("kitchen model lacks joint ") + name);
  return id;
}

}  // namespace

SharedMjModel KitchenEnv::SharedModel() {
  static std::once_flag once;
  static SharedMjModel model;
  std::call_once(once, [] {
    auto compiled = CompileMjcf(kitchen::BuildKitchenMjcf());
    SPIRL_CHECK(compiled.ok(), compiled.status().ToString());
    model = *compiled;
  });
  return model;
}

StatusOr<std::unique_ptr<KitchenEnv>> KitchenEnv::Create(const KitchenEnvOptions& options,
                                                         SharedMjModel model) {
  SPIRL_RETURN_IF_ERROR(ValidateKitchenEnvOptions(options));
  if (model == nullptr) model = SharedModel();
  if (mj_name2id(model.get(), mjOBJ_JOINT, kitchen::kKettleJoint) < 0 || model->nu != 4)
    return InvalidArgumentError("not a kitchen model");
  return std::unique_ptr<KitchenEnv>(new KitchenEnv(options, std::move(model)));
}

KitchenEnv::KitchenEnv(const KitchenEnvOptions& options, SharedMjModel model)
    : options_(options), model_(std::move(model)), data_(MakeMjData(model_.get())) {
  const mjModel* m = model_.get();
  const char* ee_joints[3] = {kitchen::kEeJointX, kitchen::kEeJointY, kitchen::kEeJointZ};
  for (int a = 0; a < 3; ++a) {
    const int j = JointId(m, ee_joints[a]);
    ee_qpos_[a] = m->jnt_qposadr[j];
    ee_dof_[a] = m->jnt_dofadr[j];
  }
  auto addresses = [&](const char* name, int* qpos, int* dof) {
    const int j = JointId(m, name);
    *qpos = m->jnt_qposadr[j];
    *dof = m->jnt_dofadr[j];
  };
  addresses(kitchen::kFingerJointLeft, &finger_qpos_, &finger_dof_);
  addresses(kitchen::kDoorJoint, &door_qpos_, &door_dof_);
  addresses(kitchen::kKettleJoint, &kettle_qpos_, &kettle_dof_);
  addresses(kitchen::kKnobJoint, &knob_qpos_, &knob_dof_);
  addresses(kitchen::kSwitchJoint, &switch_qpos_, &switch_dof_);
  SPIRL_CHECK(m->jnt_qposadr[JointId(m, kitchen::kFingerJointRight)] == finger_qpos_ + 1,
              "kitchen model: the finger joints must be adjacent");
  ee_weight_ = m->body_subtreemass[mj_name2id(m, mjOBJ_BODY, kitchen::kEeBody)] * kGravity;
  obs_spec_ = KitchenObservationSpec(options_);
  action_spec_ = KitchenActionSpec();
}

void KitchenEnv::Reset(uint64_t seed, std::span<float> obs) {
  rng_.seed(seed);
  mj_resetData(model_.get(), data_.get());
  auto symmetric = [&](double half) { return half * (2.0 * UniformUnit(rng_) - 1.0); };
  const double x = kKitchenEeStartX + symmetric(options_.start_noise);
  const double y = kKitchenEeStartY + symmetric(options_.start_noise);
  const double z = kKitchenEeStartZ;
  const double noise = options_.object_noise;
  double* q = data_->qpos;
  q[ee_qpos_[0]] = x;
  q[ee_qpos_[1]] = y;
  q[ee_qpos_[2]] = z;
  q[finger_qpos_] = q[finger_qpos_ + 1] = kitchen::kFingerOpenTarget;
  q[kettle_qpos_] = kitchen::kKettleStartX + symmetric(noise);
  q[kettle_qpos_ + 1] = kitchen::kKettleStartY + symmetric(noise);
  q[door_qpos_] = noise * UniformUnit(rng_);
  q[knob_qpos_] = noise * UniformUnit(rng_);
  q[switch_qpos_] = 0.3 * noise * UniformUnit(rng_);
  data_->ctrl[kitchen::kActuatorX] = x;
  data_->ctrl[kitchen::kActuatorY] = y;
  data_->ctrl[kitchen::kActuatorZ] = z;
  data_->ctrl[kitchen::kActuatorFingers] = kitchen::kFingerOpenTarget;
  data_->qfrc_applied[ee_dof_[2]] = ee_weight_;
  mj_forward(model_.get(), data_.get());
  rewarded_.fill(false);
  sequence_broken_ = false;
  reached_.fill(false);
  completed_ = 0;
  step_ = 0;
  success_ = done_ = physics_failed_ = left_workspace_ = false;
  WriteObservation(obs);
}

void KitchenEnv::ZeroVelocitiesAndForward() {
  for (int i = 0; i < model_->nv; ++i) data_->qvel[i] = 0.0;
  mj_forward(model_.get(), data_.get());
}

void KitchenEnv::SetDoorAngle(double angle) {
  data_->qpos[door_qpos_] = angle;
  ZeroVelocitiesAndForward();
}

void KitchenEnv::PlaceKettle(double x, double y, double z) {
  double* q = data_->qpos + kettle_qpos_;
  q[0] = x;
  q[1] = y;
  q[2] = z;
  q[3] = 1.0;
  q[4] = q[5] = q[6] = 0.0;
  ZeroVelocitiesAndForward();
}

void KitchenEnv::SetKnobAngle(double angle) {
  data_->qpos[knob_qpos_] = angle;
  ZeroVelocitiesAndForward();
}

void KitchenEnv::SetSwitchPosition(double position) {
  data_->qpos[switch_qpos_] = position;
  ZeroVelocitiesAndForward();
}

void KitchenEnv::PlaceEndEffector(double x, double y, double z, double finger_opening) {
  const double f =
      std::clamp((finger_opening - kitchen::kFingerInnerGap) / 2, 0.0, kitchen::kFingerTravel);
  double* q = data_->qpos;
  q[ee_qpos_[0]] = data_->ctrl[kitchen::kActuatorX] = x;
  q[ee_qpos_[1]] = data_->ctrl[kitchen::kActuatorY] = y;
  q[ee_qpos_[2]] = data_->ctrl[kitchen::kActuatorZ] = z;
  q[finger_qpos_] = q[finger_qpos_ + 1] = data_->ctrl[kitchen::kActuatorFingers] = f;
  ZeroVelocitiesAndForward();
}

StepResult KitchenEnv::Step(std::span<const float> action, std::span<float> obs) {
  SPIRL_CHECK(!done_, "kitchen: Step after the episode ended");
  SPIRL_CHECK(action.size() >= 4, "kitchen action needs 4 values");
  double a[4];
  for (int i = 0; i < 4; ++i)
    a[i] = std::isfinite(action[i]) ? std::clamp(action[i], -1.0f, 1.0f) : 0.0f;
  const double lo[3] = {kitchen::kEeMinX, kitchen::kEeMinY, kitchen::kEeMinZ};
  const double hi[3] = {kitchen::kEeMaxX, kitchen::kEeMaxY, kitchen::kEeMaxZ};
  for (int k = 0; k < 3; ++k)
    data_->ctrl[kitchen::kActuatorX + k] =
        std::clamp(ee(k) + options_.action_scale * a[k], lo[k], hi[k]);
  data_->ctrl[kitchen::kActuatorFingers] = kitchen::kFingerOpenTarget * (1.0 - a[3]) / 2 +
                                           kitchen::kFingerSqueezeTarget * (1.0 + a[3]) / 2;
  data_->qfrc_applied[ee_dof_[2]] = ee_weight_;
  for (int k = 0; k < options_.frame_skip && !physics_failed_; ++k) {
    mj_step(model_.get(), data_.get());
    physics_failed_ = !PhysicsHealthy();
  }
  ++step_;
  StepResult result;
  if (physics_failed_) {
    // The state is meaningless (MuJoCo may even have reset it): report the penalty only.
    result.reward = static_cast<float>(options_.failure_penalty);
    done_ = true;
  } else {
    result.reward = CreditSubtasks();
    left_workspace_ = !KettleInWorkspace();
    success_ = completed_ == static_cast<int>(options_.tasks.size());
    done_ = ((success_ || sequence_broken_) && options_.end_when_done) || left_workspace_ ||
            step_ >= options_.episode_length;
  }
  result.done = done_;
  result.info.truncated = step_ >= options_.episode_length && !physics_failed_ &&
                          !left_workspace_ &&
                          !((success_ || sequence_broken_) && options_.end_when_done);
  result.info.at_goal = success_;
  result.info.success = success_;
  result.info.step = step_;
  WriteObservation(obs);
  return result;
}

float KitchenEnv::CreditSubtasks() {
  // What the observation reports: every subtask at its goal so far, rewarded or not, so it
  // means the same in the data (any order) and in the ordered target task.
  for (Subtask s : kitchen::kAllSubtasks) {
    if (AtGoal(s)) reached_[static_cast<int>(s)] = true;
  }
  float reward = 0.0f;
  if (options_.ordered_rewards) {
    if (sequence_broken_) return 0.0f;
    // The next unrewarded target, then (if it just got its reward) the one after it, ...
    for (Subtask s : options_.tasks) {
      if (rewarded(s)) continue;
      if (!AtGoal(s)) break;
      rewarded_[static_cast<int>(s)] = true;
      ++completed_;
      reward += 1.0f;
    }
    // The next target is not at its goal now; any later unrewarded one that is got there
    // before its turn.
    if (options_.strict_order) {
      for (Subtask s : options_.tasks) {
        if (!rewarded(s) && AtGoal(s)) sequence_broken_ = true;
      }
    }
  } else {
    for (Subtask s : options_.tasks) {
      if (rewarded(s) || !AtGoal(s)) continue;
      rewarded_[static_cast<int>(s)] = true;
      ++completed_;
      reward += 1.0f;
    }
  }
  return reward;
}

bool KitchenEnv::PhysicsHealthy() const {
  const mjData* d = data_.get();
  if (d->warning[mjWARN_BADQACC].number > 0 || d->warning[mjWARN_BADQVEL].number > 0 ||
      d->warning[mjWARN_BADQPOS].number > 0 || d->warning[mjWARN_CONTACTFULL].number > 0 ||
      d->warning[mjWARN_CNSTRFULL].number > 0) {
    return false;
  }
  for (int i = 0; i < model_->nq; ++i)
    if (!std::isfinite(d->qpos[i])) return false;
  for (int i = 0; i < model_->nv; ++i)
    if (!(std::abs(d->qvel[i]) < kMaxSpeed)) return false;
  return true;
}

bool KitchenEnv::KettleInWorkspace() const {
  return std::abs(kettle(0)) < kitchen::kWallX + 0.05 &&
         std::abs(kettle(1)) < kitchen::kWallY + 0.05 && kettle(2) > -0.05 && kettle(2) < 0.8;
}

double KitchenEnv::finger_opening() const {
  return kitchen::kFingerInnerGap + data_->qpos[finger_qpos_] + data_->qpos[finger_qpos_ + 1];
}

kitchen::ObjectState KitchenEnv::object_state() const {
  kitchen::ObjectState s;
  s.door_angle = door_angle();
  s.kettle_x = kettle(0);
  s.kettle_y = kettle(1);
  s.kettle_z = kettle(2);
  const double* v = data_->qvel + kettle_dof_;
  s.kettle_speed = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  const double* quat = data_->qpos + kettle_qpos_ + 3;
  const double norm2 =
      quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3];
  // z component of the body's z axis: 1 - 2 (x^2 + y^2) for a unit quaternion.
  s.kettle_upright = norm2 > 0 ? 1.0 - 2.0 * (quat[1] * quat[1] + quat[2] * quat[2]) / norm2 : 0.0;
  s.knob_angle = knob_angle();
  s.switch_position = switch_position();
  return s;
}

bool KitchenEnv::AtGoal(Subtask subtask) const {
  return kitchen::SubtaskAtGoal(subtask, object_state(), options_.goals);
}

void KitchenEnv::WriteObservation(std::span<float> obs) const {
  SPIRL_CHECK(obs.size() >= static_cast<size_t>(obs_spec_.dim),
              "kitchen observation buffer too small");
  float* out = obs.data();
  const double* q = data_->qpos;
  const double* v = data_->qvel;
  for (int a = 0; a < 3; ++a) {
    out[a] = static_cast<float>(q[ee_qpos_[a]]);
    out[3 + a] = static_cast<float>(v[ee_dof_[a]]);
  }
  out[6] = static_cast<float>(finger_opening());
  out[7] = static_cast<float>(v[finger_dof_] + v[finger_dof_ + 1]);
  out[8] = static_cast<float>(q[door_qpos_]);
  out[9] = static_cast<float>(v[door_dof_]);
  for (int i = 0; i < 7; ++i) out[10 + i] = static_cast<float>(q[kettle_qpos_ + i]);
  for (int i = 0; i < 6; ++i) out[17 + i] = static_cast<float>(v[kettle_dof_ + i]);
  out[23] = static_cast<float>(q[knob_qpos_]);
  out[24] = static_cast<float>(v[knob_dof_]);
  out[25] = static_cast<float>(q[switch_qpos_]);
  out[26] = static_cast<float>(v[switch_dof_]);
  if (options_.observe_completion) {
    for (int i = 0; i < kitchen::kNumSubtasks; ++i) out[27 + i] = reached_[i] ? 1.0f : 0.0f;
  }
}

}  // namespace spirl::envs
