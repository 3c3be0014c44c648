#include "collect/kitchen/kitchen_policy.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "envs/seeding.h"

namespace spirl::collect {
namespace {

using namespace envs::kitchen;  // NOLINT: the scene's constants

double Gaussian(std::mt19937_64& rng) {
  // Box-Muller with platform-independent uniforms (std::normal_distribution is not).
  const double u1 = 1.0 - envs::UniformUnit(rng);
  const double u2 = envs::UniformUnit(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

constexpr double kOverTolerance = 0.006;   // m, x/y above the object before descending
constexpr double kReachTolerance = 0.004;  // m, end of a descent
constexpr double kSettledSpeed = 0.08;     // m/s
constexpr double kClosedHalf = kFingerInnerGap / 2 + kFingerThickness;  // closed plates' x extent
// Heights of the end effector (tips kFingerTipDepth lower) at work.
constexpr double kDoorGraspZ = kHandleGraspTipZ + kFingerTipDepth;
constexpr double kKettleGraspBelowBar = 0.015;  // tips below the kettle's handle bar
constexpr double kKettleLift = 0.07;
constexpr double kKnobPushZ = kKnobDiscTopZ + 0.005 + kFingerTipDepth;
constexpr double kKnobPushRadius = 0.032;
constexpr double kSwitchPushZ = kSwitchLeverBottomZ + 0.015 + kFingerTipDepth;

// The door handle bar's axis (x, y) at door angle q (kitchen_mjcf.h: hinge axis -z).
void HandleAt(double q, double* x, double* y) {
  *x = kDoorHingeX + kHandleAlong * std::cos(q) - kHandleStandoff * std::sin(q);
  *y = kDoorHingeY - kHandleAlong * std::sin(q) - kHandleStandoff * std::cos(q);
}

// Where the closed fingers' centre pushes the knob's fin when the knob is at angle q: on
// the fin's trailing side, at kKnobPushRadius from the axis, `gap` off the fin's face.
void KnobPushPoint(double q, double gap, double* x, double* y) {
  const double phi = kKnobFinAngle0 + q;
  const double ux = std::cos(phi), uy = std::sin(phi);  // along the fin
  const double tx = -uy, ty = ux;                       // direction of positive rotation
  // The closed plates are a square of half size ~kClosedHalf / kFingerHalfWidth; its extent
  // along t depends on the fin's direction.
  const double extent = kClosedHalf * std::abs(tx) + kFingerHalfWidth * std::abs(ty);
  const double back = kKnobFinHalf + extent + gap;
  *x = kKnobX + kKnobPushRadius * ux - back * tx;
  *y = kKnobY + kKnobPushRadius * uy - back * ty;
}

}  // namespace

KitchenScriptedPolicy::KitchenScriptedPolicy(std::vector<Subtask> plan,
                                             const KitchenPolicyOptions& options)
    : plan_(std::move(plan)), options_(options) {
  if (!plan_.empty()) ++counts_.attempted[static_cast<int>(plan_[0])];
}

std::vector<Subtask> KitchenScriptedPolicy::RandomPlan(int min_size, int max_size,
                                                       std::mt19937_64& rng, int max_target_run) {
  min_size = std::clamp(min_size, 1, kNumSubtasks);
  max_size = std::clamp(max_size, min_size, kNumSubtasks);
  while (true) {
    std::vector<Subtask> order(kAllSubtasks.begin(), kAllSubtasks.end());
    for (int i = kNumSubtasks - 1; i > 0; --i)
      std::swap(order[i], order[envs::UniformIndex(rng, i + 1)]);
    order.resize(min_size + envs::UniformIndex(rng, max_size - min_size + 1));
    // Every size has plans with runs of 1 (the reverse order), so the redraws end; with
    // max_target_run 2, 5 of the 48 plans of 3..4 subtasks are redrawn.
    if (max_target_run <= 0 || LongestTargetRun(order) <= max_target_run) return order;
  }
}

int KitchenScriptedPolicy::LongestTargetRun(const std::vector<Subtask>& plan) {
  int longest = 0, run = 0;
  for (size_t i = 0; i < plan.size(); ++i) {
    // kAllSubtasks, the target order, is the enum's order.
    const bool follows = i > 0 && static_cast<int>(plan[i]) == static_cast<int>(plan[i - 1]) + 1;
    run = follows ? run + 1 : 1;
    longest = std::max(longest, run);
  }
  return longest;
}

double KitchenScriptedPolicy::ReachTolerance(const envs::KitchenEnv& env) const {
  // The action noise jitters the position by ~noise x action_scale per step; a waypoint
  // counts as reached within half of that beyond the noise-free tolerance.
  return kReachTolerance + 0.5 * options_.action_noise * env.options().action_scale;
}

void KitchenScriptedPolicy::Enter(Phase phase) {
  phase_ = phase;
  phase_steps_ = 0;
}

void KitchenScriptedPolicy::Finish(const envs::KitchenEnv& env) {
  const Subtask s = plan_[index_];
  if (env.AtGoal(s)) ++counts_.succeeded[static_cast<int>(s)];
  ++index_;
  if (!finished()) ++counts_.attempted[static_cast<int>(plan_[index_])];
  Enter(Phase::kRise);
}

void KitchenScriptedPolicy::EndEpisode(const envs::KitchenEnv& env) {
  if (finished()) return;
  if (env.AtGoal(plan_[index_])) ++counts_.succeeded[static_cast<int>(plan_[index_])];
  index_ = static_cast<int>(plan_.size());
}

KitchenScriptedPolicy::Target KitchenScriptedPolicy::Plan(const envs::KitchenEnv& env) {
  switch (plan_[index_]) {
    case Subtask::kMicrowave:
      return Microwave(env);
    case Subtask::kKettle:
      return Kettle(env);
    case Subtask::kBurnerKnob:
      return Knob(env);
    case Subtask::kLightSwitch:
      return Switch(env);
  }
  return {};
}

void KitchenScriptedPolicy::Act(const envs::KitchenEnv& env, std::mt19937_64& rng, float* action) {
  const double px = env.ee(0), py = env.ee(1), pz = env.ee(2);
  Target t{px, py, std::max(pz, std::min(options_.travel_z, kEeMaxZ)), -1.0, 1.0};
  if (!finished()) {
    ++phase_steps_;
    t = Plan(env);
    if (!finished() && phase_steps_ > options_.phase_timeout) {
      // Abandon the subtask: open where the end effector is, then rise.
      if (phase_ == Phase::kOpen || phase_ == Phase::kBackOff || phase_ == Phase::kRetreat) {
        Finish(env);
      } else {
        hold_x_ = px;
        hold_y_ = py;
        hold_z_ = pz;
        Enter(Phase::kOpen);
      }
    }
  }
  const double scale = env.options().action_scale;
  const double target[3] = {t.x, t.y, t.z};
  for (int k = 0; k < 3; ++k) {
    const double a = (target[k] - env.ee(k) - options_.velocity_gain * env.ee_velocity(k)) / scale;
    action[k] = static_cast<float>(std::clamp(
        std::clamp(a, -t.limit, t.limit) + options_.action_noise * Gaussian(rng), -1.0, 1.0));
  }
  action[3] =
      static_cast<float>(std::clamp(t.grip + options_.action_noise * Gaussian(rng), -1.0, 1.0));
}

std::optional<KitchenScriptedPolicy::Target> KitchenScriptedPolicy::Approach(
    const envs::KitchenEnv& env, double ax, double ay, double az, double grip, Phase next) {
  const double px = env.ee(0), py = env.ee(1), pz = env.ee(2);
  const double reach = ReachTolerance(env);
  switch (phase_) {
    case Phase::kRise:
      if (pz >= options_.travel_z - 0.02) Enter(Phase::kOver);
      return Target{px, py, options_.travel_z, grip, 1.0};
    case Phase::kOver:
      if (std::hypot(px - ax, py - ay) < kOverTolerance + reach - kReachTolerance)
        Enter(Phase::kDescend);
      return Target{ax, ay, options_.travel_z, grip, 1.0};
    case Phase::kDescend: {
      const double limit = std::abs(pz - az) < options_.slow_zone ? options_.slow_speed : 1.0;
      // Heights matter more than x/y (the fingertips must pass below a handle bar).
      if (std::abs(pz - az) < 0.5 * (reach + kReachTolerance) &&
          std::hypot(px - ax, py - ay) < reach) {
        hold_x_ = ax;
        hold_y_ = ay;
        hold_z_ = az;
        Enter(next);
      }
      return Target{ax, ay, az, grip, limit};
    }
    default:
      return std::nullopt;
  }
}

std::optional<KitchenScriptedPolicy::Target> KitchenScriptedPolicy::Release(
    const envs::KitchenEnv& env) {
  if (phase_ == Phase::kOpen) {
    if (phase_steps_ >= options_.open_steps) Enter(Phase::kRetreat);
    return Target{hold_x_, hold_y_, hold_z_, -1.0, 1.0};
  }
  if (phase_ == Phase::kRetreat) {
    const Target up{hold_x_, hold_y_, options_.travel_z, -1.0, 1.0};
    if (env.ee(2) >= options_.travel_z - 0.02) Finish(env);
    return up;
  }
  return std::nullopt;
}

KitchenScriptedPolicy::Target KitchenScriptedPolicy::Microwave(const envs::KitchenEnv& env) {
  double hx, hy;
  HandleAt(env.door_angle(), &hx, &hy);
  if (auto t = Approach(env, hx, hy, kDoorGraspZ, -1.0, Phase::kClose)) return *t;
  if (auto t = Release(env)) return *t;
  if (phase_ == Phase::kClose) {
    if (phase_steps_ >= options_.close_steps) Enter(Phase::kWork);
    return {hold_x_, hold_y_, hold_z_, 1.0, 1.0};
  }
  // kWork: pull along the arc, aiming arc_lead ahead of the door.
  if (env.door_angle() >= options_.door_goal) {
    hold_x_ = env.ee(0);
    hold_y_ = env.ee(1);
    hold_z_ = env.ee(2);
    Enter(Phase::kOpen);
    return {hold_x_, hold_y_, hold_z_, 1.0, 1.0};
  }
  double tx, ty;
  HandleAt(std::min(env.door_angle() + options_.door_lead, options_.door_goal + 0.05), &tx, &ty);
  return {tx, ty, kDoorGraspZ, 1.0, options_.work_speed};
}

KitchenScriptedPolicy::Target KitchenScriptedPolicy::Kettle(const envs::KitchenEnv& env) {
  const double grasp_z = env.kettle(2) + kKettleHandleZ - kKettleGraspBelowBar + kFingerTipDepth;
  if (auto t = Approach(env, env.kettle(0), env.kettle(1), grasp_z, -1.0, Phase::kClose)) return *t;
  if (auto t = Release(env)) return *t;
  const double rest_grasp_z =
      kKettleRestZ + kKettleHandleZ - kKettleGraspBelowBar + kFingerTipDepth;
  switch (phase_) {
    case Phase::kClose:
      if (phase_steps_ >= options_.close_steps) Enter(Phase::kLift);
      return {hold_x_, hold_y_, hold_z_, 1.0, 1.0};
    case Phase::kLift:
      if (env.ee(2) >= rest_grasp_z + kKettleLift - 0.01 &&
          std::abs(env.ee_velocity(2)) < kSettledSpeed) {
        carry_dx_ = env.ee(0) - env.kettle(0);
        carry_dy_ = env.ee(1) - env.kettle(1);
        Enter(Phase::kCarry);
      }
      return {hold_x_, hold_y_, rest_grasp_z + kKettleLift, 1.0, options_.work_speed};
    case Phase::kCarry: {
      const double tx = kBurnerX + carry_dx_, ty = kBurnerY + carry_dy_;
      if (std::hypot(env.ee(0) - tx, env.ee(1) - ty) < ReachTolerance(env) &&
          std::hypot(env.ee_velocity(0), env.ee_velocity(1)) < kSettledSpeed) {
        Enter(Phase::kLower);
      }
      return {tx, ty, rest_grasp_z + kKettleLift, 1.0, options_.work_speed};
    }
    case Phase::kLower: {
      // Closed loop on the kettle's height (it may have slid in the grip): lower until it
      // stands on the counter, then let go.
      const double tx = kBurnerX + carry_dx_, ty = kBurnerY + carry_dy_;
      const double gap = env.kettle(2) - kKettleRestZ;
      const double tz = env.ee(2) - gap - 0.002;
      if (gap < 0.004 || (phase_steps_ > 10 && gap < 0.012)) {
        hold_x_ = env.ee(0);
        hold_y_ = env.ee(1);
        hold_z_ = env.ee(2);
        Enter(Phase::kOpen);
      }
      const double limit = gap < options_.slow_zone ? options_.slow_speed : 1.0;
      return {tx, ty, tz, 1.0, limit};
    }
    default:
      return {env.ee(0), env.ee(1), env.ee(2), -1.0, 1.0};
  }
}

KitchenScriptedPolicy::Target KitchenScriptedPolicy::Knob(const envs::KitchenEnv& env) {
  double ax, ay;
  KnobPushPoint(env.knob_angle(), 0.025, &ax, &ay);
  if (auto t = Approach(env, ax, ay, kKnobPushZ, 1.0, Phase::kWork)) return *t;
  if (phase_ == Phase::kWork) {
    if (env.knob_angle() >= options_.knob_goal) {
      Enter(Phase::kBackOff);
    } else {
      double tx, ty;
      KnobPushPoint(std::min(env.knob_angle() + options_.knob_lead, kKnobMaxAngle), 0.0, &tx, &ty);
      return {tx, ty, kKnobPushZ, 1.0, options_.work_speed};
    }
  }
  if (phase_ == Phase::kBackOff) {
    double bx, by;
    KnobPushPoint(env.knob_angle(), 0.02, &bx, &by);
    if (std::hypot(env.ee(0) - bx, env.ee(1) - by) < 2 * ReachTolerance(env)) {
      hold_x_ = bx;
      hold_y_ = by;
      Enter(Phase::kRetreat);
    }
    return {bx, by, kKnobPushZ, 1.0, options_.slow_speed};
  }
  if (auto t = Release(env)) return *t;
  return {env.ee(0), env.ee(1), env.ee(2), 1.0, 1.0};
}

KitchenScriptedPolicy::Target KitchenScriptedPolicy::Switch(const envs::KitchenEnv& env) {
  // The closed fingers' centre when touching the lever's -x face.
  const double touch_x = kSwitchX + env.switch_position() - kSwitchLeverHalf - kClosedHalf - 0.001;
  if (auto t = Approach(env, touch_x - 0.03, kSwitchY, kSwitchPushZ, 1.0, Phase::kWork)) return *t;
  if (phase_ == Phase::kWork) {
    if (env.switch_position() >= options_.switch_goal) {
      hold_x_ = touch_x - 0.02;
      hold_y_ = kSwitchY;
      Enter(Phase::kBackOff);
    } else {
      return {touch_x + 0.03, kSwitchY, kSwitchPushZ, 1.0, options_.work_speed};
    }
  }
  if (phase_ == Phase::kBackOff) {
    if (std::abs(env.ee(0) - hold_x_) < 2 * ReachTolerance(env)) Enter(Phase::kRetreat);
    return {hold_x_, hold_y_, kSwitchPushZ, 1.0, options_.slow_speed};
  }
  if (auto t = Release(env)) return *t;
  return {env.ee(0), env.ee(1), env.ee(2), 1.0, 1.0};
}

}  // namespace spirl::collect
