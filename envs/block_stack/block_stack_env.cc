#include "envs/block_stack/block_stack_env.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "common/sync/mutex.h"
#include "envs/seeding.h"

namespace spirl::envs {
namespace {

constexpr double kGravity = 9.81;
// m/s or rad/s: far beyond anything the servos cause (the gripper tops out near 2.4 m/s, a
// block knocked by a finger spins at up to ~50 rad/s); faster means a blown-up simulation.
constexpr double kMaxSpeed = 300.0;

}  // namespace

namespace {

int JointId(const mjModel* m, const std::string& name) {
  const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
  SPIRL_CHECK(id >= 0, "block_stack model lacks joint " + name);
  return id;
}

}  // namespace

SharedMjModel BlockStackEnv::ModelFor(int num_blocks) {
  static Mutex mutex;
  static std::map<int, SharedMjModel> models;
  MutexLock lock(&mutex);
  SharedMjModel& model = models[num_blocks];
  if (model == nullptr) {
    BlockStackModelOptions options;
    options.num_blocks = num_blocks;
    auto compiled = CompileMjcf(BuildBlockStackMjcf(options));
    SPIRL_CHECK(compiled.ok(), compiled.status().ToString());
    model = *compiled;
  }
  return model;
}

StatusOr<std::unique_ptr<BlockStackEnv>> BlockStackEnv::Create(const BlockStackEnvOptions& options,
                                                               SharedMjModel model) {
  SPIRL_RETURN_IF_ERROR(ValidateBlockStackEnvOptions(options));
  if (options.wall_y != BlockStackEnvOptions{}.wall_y && model == nullptr) {
    BlockStackModelOptions m;
    m.num_blocks = options.num_blocks;
    m.wall_y = options.wall_y;
    SPIRL_ASSIGN_OR_RETURN(model, CompileMjcf(BuildBlockStackMjcf(m)));
  }
  if (model == nullptr) model = ModelFor(options.num_blocks);
  if (mj_name2id(model.get(), mjOBJ_JOINT, (BlockName(options.num_blocks - 1) + "_y").c_str()) <
          0 ||
      mj_name2id(model.get(), mjOBJ_JOINT, (BlockName(options.num_blocks) + "_y").c_str()) >= 0) {
    return InvalidArgumentError("block_stack model does not have num_blocks = " +
                                std::to_string(options.num_blocks) + " blocks");
  }
  return std::unique_ptr<BlockStackEnv>(new BlockStackEnv(options, std::move(model)));
}

BlockStackEnv::BlockStackEnv(const BlockStackEnvOptions& options, SharedMjModel model)
    : options_(options), model_(std::move(model)), data_(MakeMjData(model_.get())) {
  const mjModel* m = model_.get();
  const int jy = JointId(m, kGripperJointY), jz = JointId(m, kGripperJointZ);
  qpos_y_ = m->jnt_qposadr[jy];
  qpos_z_ = m->jnt_qposadr[jz];
  dof_y_ = m->jnt_dofadr[jy];
  dof_z_ = m->jnt_dofadr[jz];
  qpos_finger_ = m->jnt_qposadr[JointId(m, kFingerJointLeft)];
  finger_geom_left_ = mj_name2id(m, mjOBJ_GEOM, kFingerGeomLeft);
  finger_geom_right_ = mj_name2id(m, mjOBJ_GEOM, kFingerGeomRight);
  SPIRL_CHECK(finger_geom_left_ >= 0 && finger_geom_right_ >= 0 && m->nu == 3,
              "not a block_stack model");
  for (int i = 0; i < options_.num_blocks; ++i) {
    const int j = JointId(m, BlockName(i) + "_y");
    block_qpos_.push_back(m->jnt_qposadr[j]);
    block_dof_.push_back(m->jnt_dofadr[j]);
    block_geom_.push_back(mj_name2id(m, mjOBJ_GEOM, BlockName(i).c_str()));
  }
  gripper_weight_ = m->body_subtreemass[mj_name2id(m, mjOBJ_BODY, kGripperBody)] * kGravity;
  tolerances_.block_size = 0.05;
  options_.nearby_blocks = std::min(options_.nearby_blocks, options_.num_blocks);
  obs_spec_ = BlockStackObservationSpec(options_);
  action_spec_ = BlockStackActionSpec();
  grasped_.assign(options_.num_blocks, false);
  grasp_run_.assign(options_.num_blocks, 0);
  lift_flag_.assign(options_.num_blocks, false);
  above_flag_.assign(options_.num_blocks, false);
}

void BlockStackEnv::PlaceBlocks() {
  const int n = options_.num_blocks;
  std::vector<double> ys(n);
  if (options_.placement == BlockPlacement::kRow) {
    for (int i = 0; i < n; ++i) ys[i] = (i - (n - 1) / 2.0) * options_.row_spacing;
  } else {
    // Uniform spacing with random slack: sort n draws of the free length, then add the
    // minimum gaps back. Exactly uniform over valid placements, never rejects.
    const double span = 2 * options_.placement_half_width;
    const double free = span - (n - 1) * options_.min_block_gap;
    for (int i = 0; i < n; ++i) ys[i] = free * UniformUnit(rng_);
    std::sort(ys.begin(), ys.end());
    for (int i = 0; i < n; ++i)
      ys[i] += -options_.placement_half_width + i * options_.min_block_gap;
    // Shuffle which block sits where, so block indices carry no order.
    for (int i = n - 1; i > 0; --i) std::swap(ys[i], ys[UniformIndex(rng_, i + 1)]);
  }
  for (int i = 0; i < n; ++i) {
    data_->qpos[block_qpos_[i]] = ys[i];
    data_->qpos[block_qpos_[i] + 1] = tolerances_.block_size / 2;
    data_->qpos[block_qpos_[i] + 2] = 0.0;
  }
}

void BlockStackEnv::Reset(uint64_t seed, std::span<float> obs) {
  rng_.seed(seed);
  mj_resetData(model_.get(), data_.get());
  PlaceBlocks();
  double y = options_.gripper_start_y;
  if (options_.random_gripper_start)
    y = options_.placement_half_width * (2.0 * UniformUnit(rng_) - 1.0);
  data_->qpos[qpos_y_] = y;
  data_->qpos[qpos_z_] = options_.gripper_start_z;
  data_->qpos[qpos_finger_] = data_->qpos[qpos_finger_ + 1] = 0.9 * kFingerTravel;
  data_->ctrl[kActuatorY] = y;
  data_->ctrl[kActuatorZ] = options_.gripper_start_z;
  data_->ctrl[kActuatorFingers] = 0.9 * kFingerTravel;
  data_->qfrc_applied[dof_z_] = gripper_weight_;
  mj_forward(model_.get(), data_.get());
  std::fill(grasped_.begin(), grasped_.end(), false);
  std::fill(grasp_run_.begin(), grasp_run_.end(), 0);
  std::fill(lift_flag_.begin(), lift_flag_.end(), false);
  std::fill(above_flag_.begin(), above_flag_.end(), false);
  step_ = 0;
  stacked_ = max_stacked_ = CountedStackedBlocks(tower_state());
  success_ = done_ = physics_failed_ = left_workspace_ = false;
  WriteObservation(obs);
}

Status BlockStackEnv::CopyStateFrom(const Env& env) {
  const auto* scene = dynamic_cast<const BlockStackEnv*>(&env);
  if (scene == nullptr)
    return InvalidArgumentError("block_stack: cannot copy another domain's state");
  const BlockStackEnv& other = *scene;
  if (model_.get() != other.model_.get() || options_.num_blocks != other.options_.num_blocks ||
      options_.episode_length != other.options_.episode_length) {
    return InvalidArgumentError(
        "block_stack: cannot copy the state of a scene with another model or options");
  }
  mj_copyData(data_.get(), model_.get(), other.data_.get());
  grasped_ = other.grasped_;
  lift_flag_ = other.lift_flag_;
  above_flag_ = other.above_flag_;
  grasp_run_ = other.grasp_run_;
  step_ = other.step_;
  stacked_ = other.stacked_;
  max_stacked_ = other.max_stacked_;
  success_ = other.success_;
  done_ = other.done_;
  physics_failed_ = other.physics_failed_;
  left_workspace_ = other.left_workspace_;
  rng_ = other.rng_;
  return OkStatus();
}

void BlockStackEnv::PlaceBlock(int i, double y, double z, double angle) {
  SPIRL_CHECK(i >= 0 && i < options_.num_blocks, "PlaceBlock: no block " + std::to_string(i));
  data_->qpos[block_qpos_[i]] = y;
  data_->qpos[block_qpos_[i] + 1] = z;
  data_->qpos[block_qpos_[i] + 2] = angle;
  for (int k = 0; k < 3; ++k) data_->qvel[block_dof_[i] + k] = 0.0;
  mj_forward(model_.get(), data_.get());
  stacked_ = CountedStackedBlocks(tower_state());
  max_stacked_ = std::max(max_stacked_, stacked_);
}

void BlockStackEnv::PlaceGripper(double y, double z, double opening) {
  const double q = std::clamp((opening - kFingerInnerGap) / 2, 0.0, kFingerTravel);
  data_->qpos[qpos_y_] = data_->ctrl[kActuatorY] = y;
  data_->qpos[qpos_z_] = data_->ctrl[kActuatorZ] = z;
  data_->qpos[qpos_finger_] = data_->qpos[qpos_finger_ + 1] = data_->ctrl[kActuatorFingers] = q;
  data_->qvel[dof_y_] = data_->qvel[dof_z_] = 0.0;
  mj_forward(model_.get(), data_.get());
}

StepResult BlockStackEnv::Step(std::span<const float> action, std::span<float> obs) {
  SPIRL_CHECK(!done_, "BlockStackEnv::Step after the episode ended");
  SPIRL_CHECK(action.size() >= 3, "block_stack action needs 3 values");
  double a[3];
  for (int i = 0; i < 3; ++i)
    a[i] = std::isfinite(action[i]) ? std::clamp(action[i], -1.0f, 1.0f) : 0.0f;
  const double y_limit = options_.wall_y - (kFingerInnerGap / 2 + kFingerTravel + kFingerThickness);
  data_->ctrl[kActuatorY] =
      std::clamp(gripper_y() + options_.action_scale * a[0], -y_limit, y_limit);
  data_->ctrl[kActuatorZ] =
      std::clamp(gripper_z() + options_.action_scale * a[1], kGripperMinZ, kGripperMaxZ);
  data_->ctrl[kActuatorFingers] = 0.9 * kFingerTravel * (1.0 - a[2]) / 2;
  data_->qfrc_applied[dof_z_] = gripper_weight_;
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
    const TowerState tower = tower_state();
    for (int i = 0; i < options_.num_blocks; ++i) {
      grasp_run_[i] = Grasping(i) && tower.lifted[i] ? grasp_run_[i] + 1 : 0;
      grasped_[i] = grasped_[i] || grasp_run_[i] >= options_.grasp_steps;
    }
    stacked_ = CountedStackedBlocks(tower);
    max_stacked_ = std::max(max_stacked_, stacked_);
    result.reward = ComputeReward(tower);
    left_workspace_ = !BlocksInWorkspace();
    done_ = left_workspace_ || step_ >= options_.episode_length;
  }
  success_ = success_ || max_stacked_ >= options_.success_stacked_blocks;
  result.done = done_;
  result.info.truncated = step_ >= options_.episode_length && !physics_failed_ && !left_workspace_;
  result.info.at_goal = stacked_ >= options_.success_stacked_blocks;
  result.info.success = success_;
  result.info.step = step_;
  WriteObservation(obs);
  return result;
}

double BlockStackEnv::CountedStackedBlocks(const TowerState& tower) const {
  if (!options_.require_grasp) return tower.tower_height / tolerances_.block_size;
  return CountedTowerHeight(tower, grasped_) / tolerances_.block_size;
}

float BlockStackEnv::ComputeReward(const TowerState& tower) {
  double reward = options_.level_reward * CountedStackedBlocks(tower);
  for (int i = 0; i < options_.num_blocks; ++i) {
    const bool eligible = !options_.require_grasp || grasped_[i];
    bool lifted = eligible && tower.lifted[i];
    bool above = eligible && tower.above[i];
    if (options_.sticky_lift_flags) {
      lift_flag_[i] = lift_flag_[i] || lifted;
      above_flag_[i] = above_flag_[i] || above;
      lifted = lift_flag_[i];
      above = above_flag_[i];
    }
    reward += above ? 2.0 : (lifted ? 1.0 : 0.0);
  }
  return static_cast<float>(reward);
}

bool BlockStackEnv::PhysicsHealthy() const {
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

bool BlockStackEnv::BlocksInWorkspace() const {
  for (int i = 0; i < options_.num_blocks; ++i) {
    const BlockCentre b = block(i);
    if (!(std::abs(b.y) < options_.wall_y + 0.05 && b.z > -0.05 && b.z < 1.2)) return false;
  }
  return true;
}

double BlockStackEnv::finger_opening() const {
  return kFingerInnerGap + data_->qpos[qpos_finger_] + data_->qpos[qpos_finger_ + 1];
}

BlockCentre BlockStackEnv::block(int i) const {
  return {data_->qpos[block_qpos_[i]], data_->qpos[block_qpos_[i] + 1]};
}

double BlockStackEnv::block_angle(int i) const { return data_->qpos[block_qpos_[i] + 2]; }

std::vector<BlockCentre> BlockStackEnv::blocks() const {
  std::vector<BlockCentre> out(options_.num_blocks);
  for (int i = 0; i < options_.num_blocks; ++i) out[i] = block(i);
  return out;
}

bool BlockStackEnv::Grasping(int i) const {
  bool left = false, right = false;
  const int g = block_geom_[i];
  for (int c = 0; c < data_->ncon; ++c) {
    const mjContact& con = data_->contact[c];
    const int other = con.geom1 == g ? con.geom2 : (con.geom2 == g ? con.geom1 : -1);
    left = left || other == finger_geom_left_;
    right = right || other == finger_geom_right_;
  }
  return left && right;
}

TowerState BlockStackEnv::tower_state() const {
  const std::vector<BlockCentre> b = blocks();
  return ComputeTowerState(b, tolerances_);
}

void BlockStackEnv::WriteObservation(std::span<float> obs) const {
  SPIRL_CHECK(obs.size() >= static_cast<size_t>(obs_spec_.dim),
              "block_stack observation buffer too small");
  float* out = obs.data();
  out[0] = 0.0f;
  out[1] = static_cast<float>(gripper_y());
  out[2] = static_cast<float>(gripper_z());
  out[3] = 0.0f;
  out[4] = static_cast<float>(gripper_vy());
  out[5] = static_cast<float>(gripper_vz());
  out[6] = 0.0f;
  out[7] = static_cast<float>(finger_opening());
  for (int i = 0; i < options_.num_blocks; ++i) {
    const BlockCentre b = block(i);
    out[8 + 3 * i] = 0.0f;
    out[9 + 3 * i] = static_cast<float>(b.y);
    out[10 + 3 * i] = static_cast<float>(b.z);
  }
  // The optional parts follow in BlockStackObservationSpec's order.
  float* part = out + 8 + 3 * options_.num_blocks;
  WriteNearbyBlocks(part);
  part += 2 * options_.nearby_blocks;
  WriteLocalView(part);
  part += options_.local_view_cells * options_.local_view_cells;
  if (options_.tower_top) {
    WriteTowerTop(part);
    part += 3;
  }
  if (options_.reward_flags) {
    for (int i = 0; i < options_.num_blocks; ++i) {
      part[3 * i] = grasped_[i] ? 1.0f : 0.0f;
      part[3 * i + 1] = lift_flag_[i] ? 1.0f : 0.0f;
      part[3 * i + 2] = above_flag_[i] ? 1.0f : 0.0f;
    }
    part += 3 * options_.num_blocks;
  }
  if (options_.time_left) {
    *part = static_cast<float>(options_.episode_length - std::min(step_, options_.episode_length)) /
            static_cast<float>(options_.episode_length);
  }
}

void BlockStackEnv::WriteLocalView(float* out) const {
  const int n = options_.local_view_cells;
  if (n == 0) return;
  const double cell = options_.local_view_cell, half = tolerances_.block_size / 2;
  const double y0 = gripper_y() - 0.5 * n * cell, z0 = gripper_z() - 0.5 * n * cell;
  auto overlap = [](double lo, double hi, double a, double b) {
    return std::max(0.0, std::min(hi, b) - std::max(lo, a));
  };
  const std::vector<BlockCentre> b = blocks();
  for (int r = 0; r < n; ++r) {
    const double zl = z0 + r * cell, zh = zl + cell;
    for (int c = 0; c < n; ++c) {
      const double yl = y0 + c * cell, yh = yl + cell;
      double covered = overlap(zl, zh, -1e9, 0.0) * cell;  // the table
      for (const BlockCentre& k : b) {
        covered +=
            overlap(yl, yh, k.y - half, k.y + half) * overlap(zl, zh, k.z - half, k.z + half);
      }
      out[r * n + c] = static_cast<float>(std::min(1.0, covered / (cell * cell)));
    }
  }
}

void BlockStackEnv::WriteTowerTop(float* out) const {
  const std::vector<BlockCentre> b = blocks();
  const TowerState state = tower_state();
  const double gy = gripper_y(), gz = gripper_z(), size = tolerances_.block_size;
  // Heights compare in whole blocks, so blocks on the table tie and the nearest wins.
  int best = -1;
  long best_level = -1;
  double best_d2 = 0.0;
  for (size_t i = 0; i < b.size(); ++i) {
    if (!state.supported[i]) continue;
    const long level = std::lround(state.lift_height[i] / size);
    const double dy = b[i].y - gy, dz = b[i].z - gz, d2 = dy * dy + dz * dz;
    if (level > best_level || (level == best_level && d2 < best_d2)) {
      best = static_cast<int>(i);
      best_level = level;
      best_d2 = d2;
    }
  }
  if (best < 0) {  // nothing supported (every block in the air): no tower
    out[0] = out[1] = out[2] = 0.0f;
    return;
  }
  out[0] = static_cast<float>(b[best].y - gy);
  out[1] = static_cast<float>(b[best].z - gz);
  out[2] = static_cast<float>(best_level + 1);
}

void BlockStackEnv::WriteNearbyBlocks(float* out) const {
  const int k = options_.nearby_blocks;
  if (k == 0) return;
  const double gy = gripper_y(), gz = gripper_z();
  struct Offset {
    double d2, dy, dz;
    int index;
  };
  std::vector<Offset> offsets;
  offsets.reserve(options_.num_blocks);
  for (int i = 0; i < options_.num_blocks; ++i) {
    const BlockCentre b = block(i);
    const double dy = b.y - gy, dz = b.z - gz;
    offsets.push_back({dy * dy + dz * dz, dy, dz, i});
  }
  // Ties (blocks at exactly equal distance) break by block index, so the view is a
  // deterministic function of the scene.
  std::partial_sort(offsets.begin(), offsets.begin() + k, offsets.end(),
                    [](const Offset& a, const Offset& b) {
                      return a.d2 != b.d2 ? a.d2 < b.d2 : a.index < b.index;
                    });
  for (int j = 0; j < k; ++j) {
    out[2 * j] = static_cast<float>(offsets[j].dy);
    out[2 * j + 1] = static_cast<float>(offsets[j].dz);
  }
}

}  // namespace spirl::envs
