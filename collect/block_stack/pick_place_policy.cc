#include "collect/block_stack/pick_place_policy.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "envs/seeding.h"

namespace spirl::collect {
namespace {

double Gaussian(std::mt19937_64& rng) {
  // Box-Muller with platform-independent uniforms (std::normal_distribution is not).
  const double u1 = 1.0 - envs::UniformUnit(rng);
  const double u2 = envs::UniformUnit(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

constexpr double kPositionTolerance = 0.004;  // m
constexpr double kSettledSpeed = 0.1;         // m/s (action noise alone jitters ~0.15)
constexpr double kHeldTolerance = 0.02;       // m the carried block may slip before failing

}  // namespace

PickPlacePolicy::PickPlacePolicy(std::vector<TowerPlan> plan, const PickPlaceOptions& options)
    : plan_(std::move(plan)), options_(options) {
  plan_.erase(std::remove_if(plan_.begin(), plan_.end(),
                             [](const TowerPlan& t) {
                               return t.first < 1 ||
                                      static_cast<size_t>(t.first) >= t.blocks.size();
                             }),
              plan_.end());
  if (!plan_.empty()) {
    attempted_ = 1;
    level_ = plan_[0].first;
  }
}

std::vector<int> PickPlacePolicy::ShuffledBlocks(int num_blocks, std::mt19937_64& rng) {
  std::vector<int> order(num_blocks);
  for (int i = 0; i < num_blocks; ++i) order[i] = i;
  for (int i = num_blocks - 1; i > 0; --i)
    std::swap(order[i], order[envs::UniformIndex(rng, i + 1)]);
  return order;
}

std::vector<TowerPlan> PickPlacePolicy::RandomPlan(int num_blocks, int min_height, int max_height,
                                                   std::mt19937_64& rng) {
  const std::vector<int> order = ShuffledBlocks(num_blocks, rng);
  std::vector<TowerPlan> plan;
  size_t next = 0;
  while (order.size() - next >= 2) {
    const int h = min_height + envs::UniformIndex(rng, max_height - min_height + 1);
    const size_t end = std::min(order.size(), next + static_cast<size_t>(h));
    plan.push_back({std::vector<int>(order.begin() + next, order.begin() + end)});
    next = end;
  }
  return plan;
}

void PickPlacePolicy::Enter(Phase phase) {
  phase_ = phase;
  phase_steps_ = 0;
  via_active_ = false;
}

double PickPlacePolicy::TravelHeight(const envs::BlockStackEnv& env) const {
  const double half = env.tolerances().block_size / 2;
  const int carried = finished() ? -1 : plan_[tower_].blocks[level_];
  double top = 0.0;
  for (int i = 0; i < env.num_blocks(); ++i) {
    if (i != carried) top = std::max(top, env.block(i).z + half);
  }
  return std::clamp(top + envs::kFingerTipDepth + options_.travel_clearance + 0.01, 0.15,
                    envs::kGripperMaxZ - 0.02);
}

void PickPlacePolicy::FinishPlacement(const envs::BlockStackEnv& env, bool ok) {
  const std::vector<int>& blocks = plan_[tower_].blocks;
  if (ok) {
    ++placements_;
    ++level_;
    if (level_ < static_cast<int>(blocks.size())) {
      Enter(Phase::kRise);
      return;
    }
    // The tower counts as built when every block still rests on the one below.
    bool standing = true;
    for (size_t k = 1; k < blocks.size(); ++k) {
      standing = standing &&
                 envs::RestsOn(env.block(blocks[k]), env.block(blocks[k - 1]), env.tolerances());
    }
    ++(standing ? built_ : failed_);
  } else {
    ++failed_;
  }
  ++tower_;
  level_ = finished() ? 1 : plan_[tower_].first;
  if (!finished()) ++attempted_;
  Enter(Phase::kRise);
}

void PickPlacePolicy::Act(const envs::BlockStackEnv& env, std::mt19937_64& rng, float* action) {
  const double gy = env.gripper_y(), gz = env.gripper_z();
  const double vy = env.gripper_vy(), vz = env.gripper_vz();
  double ty = gy, tz = gz, grip = -1.0, limit = 1.0;
  if (!finished()) {
    ++phase_steps_;
    const std::vector<int>& blocks = plan_[tower_].blocks;
    const envs::BlockCentre b = env.block(blocks[level_]);
    const envs::BlockCentre t = env.block(blocks[level_ - 1]);
    const double half = env.tolerances().block_size / 2;
    const double travel = TravelHeight(env);
    const bool held = std::abs(gz - b.z - carry_offset_) < kHeldTolerance;
    const bool settled_y = std::abs(vy) < kSettledSpeed;
    switch (phase_) {
      case Phase::kRise:
        ty = gy;
        tz = travel;
        if (gz >= travel - 0.01) Enter(Phase::kOverBlock);
        break;
      case Phase::kOverBlock:
        ty = b.y;
        tz = travel;
        if (std::abs(gy - ty) < 1.5 * kPositionTolerance) Enter(Phase::kDescend);
        break;
      case Phase::kDescend:
        ty = b.y;
        tz = b.z + envs::kFingerTipDepth - options_.grasp_depth;
        if (std::abs(gz - tz) < options_.slow_zone) limit = options_.slow_speed;
        if (std::abs(gz - tz) < kPositionTolerance && std::abs(gy - ty) < kPositionTolerance) {
          hold_y_ = ty;
          hold_z_ = std::max(tz, envs::kGripperMinZ);
          Enter(Phase::kClose);
        }
        break;
      case Phase::kClose:
        ty = hold_y_;
        tz = hold_z_;
        grip = 1.0;
        if (phase_steps_ >= options_.close_steps) {
          carry_offset_ = gz - b.z;
          Enter(Phase::kLift);
        }
        break;
      case Phase::kLift:
        ty = hold_y_;
        tz = travel;
        grip = 1.0;
        if (!held) return FinishPlacement(env, false), Act(env, rng, action);
        if (gz >= travel - 0.01) Enter(Phase::kOverTower);
        break;
      case Phase::kOverTower:
        ty = t.y;
        tz = travel;
        grip = 1.0;
        if (!held) return FinishPlacement(env, false), Act(env, rng, action);
        if (std::abs(gy - ty) < kPositionTolerance && settled_y) Enter(Phase::kLower);
        break;
      case Phase::kLower: {
        ty = t.y;
        const double gap = (b.z - half) - (t.z + half) - options_.release_gap;
        tz = gz - gap;
        grip = 1.0;
        if (std::abs(gap) < options_.slow_zone) limit = options_.slow_speed;
        if (!held) return FinishPlacement(env, false), Act(env, rng, action);
        if (std::abs(gap) < 0.5 * kPositionTolerance) {
          hold_y_ = gy;
          hold_z_ = gz;
          Enter(Phase::kOpen);
        }
        break;
      }
      case Phase::kOpen:
        ty = hold_y_;
        tz = hold_z_;
        grip = -1.0;
        if (phase_steps_ >= options_.open_steps) Enter(Phase::kRetreat);
        break;
      case Phase::kRetreat:
        ty = hold_y_;
        tz = std::min(travel, hold_z_ + 0.06);
        grip = -1.0;
        if (gz >= tz - 0.01) {
          FinishPlacement(env, envs::RestsOn(b, t, env.tolerances()));
          return Act(env, rng, action);
        }
        break;
    }
    if (phase_steps_ > options_.phase_timeout) {
      FinishPlacement(env, false);
      return Act(env, rng, action);
    }
    const bool travel_move = phase_ == Phase::kOverBlock || phase_ == Phase::kOverTower;
    if (travel_move && phase_steps_ == 1 && options_.via_point_offset > 0.0) {
      const double along = 0.2 + 0.6 * envs::UniformUnit(rng);
      const double length = std::hypot(ty - gy, tz - gz);
      via_y_ = gy + along * (ty - gy);
      via_z_ = std::min(
          gz + along * (tz - gz) + options_.via_point_offset * envs::UniformUnit(rng) * length,
          envs::kGripperMaxZ - 0.02);
      via_active_ = true;
    }
    if (via_active_ && std::hypot(gy - via_y_, gz - via_z_) < options_.via_point_tolerance)
      via_active_ = false;
    if (via_active_) {
      ty = via_y_;
      tz = via_z_;
    }
  }
  const double scale = env.options().action_scale;
  const double ay = (ty - gy - options_.velocity_gain * vy) / scale;
  const double az = (tz - gz - options_.velocity_gain * vz) / scale;
  const double clean[3] = {std::clamp(ay, -limit, limit), std::clamp(az, -limit, limit),
                           std::clamp(grip, -1.0, 1.0)};
  for (int i = 0; i < 3; ++i) {
    clean_action_[i] = static_cast<float>(clean[i]);
    action[i] =
        static_cast<float>(std::clamp(clean[i] + options_.action_noise * Gaussian(rng), -1.0, 1.0));
  }
}

}  // namespace spirl::collect
