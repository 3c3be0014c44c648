#pragma once
// MJCF for the kitchen scene (actor/envs/kitchen/): a counter (floor plane z = 0) with
// walls, an end effector on three world-axis slide joints (x, y, z) with force-limited
// position servos, a parallel gripper whose two plates close along x on coupled slides, and
// four articulated objects:
//   microwave  cabinet with a door on a vertical hinge (axis -z, so the angle grows as the
//              door swings out towards -y) and a vertical handle bar standing off its face;
//   kettle     a free body (cylinder) with a handle bar along y on two posts on top;
//   burner     a knob on a vertical hinge with a radial fin to push (angle grows
//              counter-clockwise seen from above);
//   switch     a light-switch lever on a slider along +x.
// Contact filtering: static geoms (floor, walls, cabinet, knob base, rail) contype 1,
// conaffinity 6; moving parts of fixtures (door, knob, slider) contype 8, conaffinity 6, so
// they never touch their own bases (no wasted contact slots); kettle 4 / 11; gripper 2 /
// 13. Physics for MuJoCo 2.2.2: Euler, dt 0.002, pyramidal cone, condim 3, solref
// "0.01 1", solimp "0.95 0.99 0.001"; gravity on the end effector is cancelled by the
// environment through qfrc_applied (2.2.2 has no gravcomp).

#include <string>

namespace spirl::envs::kitchen {

// Settings of the compiled model.
struct KitchenModelOptions {
  double timestep = 0.002;
  double kettle_mass = 0.4;  // kg, body and handle
};

// Names the environment and the policy rely on.
inline constexpr const char* kEeBody = "ee";
inline constexpr const char* kEeJointX = "ee_x";
inline constexpr const char* kEeJointY = "ee_y";
inline constexpr const char* kEeJointZ = "ee_z";
inline constexpr const char* kFingerJointLeft = "finger_left";  // plate at -x
inline constexpr const char* kFingerJointRight = "finger_right";
inline constexpr const char* kDoorJoint = "microwave_door";
inline constexpr const char* kKettleJoint = "kettle";
inline constexpr const char* kKettleBody = "kettle";
inline constexpr const char* kKnobJoint = "burner_knob";
inline constexpr const char* kSwitchJoint = "light_switch";
// Actuator order: ee x, y, z servos, finger servo.
inline constexpr int kActuatorX = 0, kActuatorY = 1, kActuatorZ = 2, kActuatorFingers = 3;

// Gripper: plates' inner faces at x = +-(kFingerInnerGap / 2 + q) from the end effector,
// q the finger joint in [0, kFingerTravel]; plates span z in [-kFingerTipDepth, -0.01]
// below the end-effector origin and y in +-kFingerHalfWidth.
inline constexpr double kFingerInnerGap = 0.004;
inline constexpr double kFingerTravel = 0.035;
inline constexpr double kFingerThickness = 0.01;
inline constexpr double kFingerHalfWidth = 0.02;
inline constexpr double kFingerTipDepth = 0.08;
// Finger servo: kp 1000, force limit 15 N; the "closed" target lies beyond the joint limit
// (q = kFingerSqueezeTarget < 0), so a grasp always squeezes at the force limit.
inline constexpr double kFingerSqueezeTarget = -0.015;
inline constexpr double kFingerOpenTarget = kFingerTravel;

// End-effector range (servo targets are clipped to it); the walls' inner faces are at
// x = +-kWallX, y = +-kWallY.
inline constexpr double kEeMinX = -0.42, kEeMaxX = 0.42;
inline constexpr double kEeMinY = -0.32, kEeMaxY = 0.32;
inline constexpr double kEeMinZ = kFingerTipDepth + 0.005, kEeMaxZ = 0.45;
inline constexpr double kWallX = 0.5, kWallY = 0.4;

// Microwave: hinge line at (kDoorHingeX, kDoorHingeY); in the door frame (x along the
// closed door, y outwards negative) the handle bar's axis is at (kHandleAlong,
// -kHandleStandoff) and spans z in [kHandleBottomZ, kHandleTopZ] (radius kHandleRadius); one
// arm joins its lower end to the door, below the plates of a gripper that holds the bar
// (an arm between the plates would wedge them as the door turns).
inline constexpr double kDoorHingeX = -0.37, kDoorHingeY = 0.095;
inline constexpr double kDoorWidth = 0.22, kDoorTopZ = 0.22;
inline constexpr double kHandleAlong = 0.19, kHandleStandoff = 0.05;
inline constexpr double kHandleBottomZ = 0.05, kHandleTopZ = 0.135, kHandleRadius = 0.008;
inline constexpr double kDoorMaxAngle = 1.6;
// Fingertips' height when holding the door handle.
inline constexpr double kHandleGraspTipZ = 0.085;

// Kettle: cylinder of radius kKettleRadius, resting centre height kKettleRestZ; handle bar
// along y at kKettleHandleZ above the centre (radius kHandleRadius), posts at y = +-0.04.
inline constexpr double kKettleStartX = 0.05, kKettleStartY = -0.15;
inline constexpr double kKettleRadius = 0.05, kKettleRestZ = 0.05;
inline constexpr double kKettleHandleZ = 0.085;
// The burner the kettle goes onto (a flat visual disc; the kettle stands on the counter).
inline constexpr double kBurnerX = 0.1, kBurnerY = 0.2;

// Burner knob: vertical axis at (kKnobX, kKnobY); the fin points along kKnobFinAngle0
// (world angle, rad) at angle 0, reaches kKnobFinLength from the axis, kKnobFinHalf thick,
// z in [kKnobFinBottomZ, kKnobFinTopZ]; the knob disc (radius kKnobDiscRadius) tops at
// kKnobDiscTopZ.
inline constexpr double kKnobX = 0.25, kKnobY = -0.22;
inline constexpr double kKnobFinAngle0 = -1.5707963267948966;  // pointing -y
inline constexpr double kKnobFinLength = 0.045, kKnobFinHalf = 0.004;
inline constexpr double kKnobFinBottomZ = 0.015, kKnobFinTopZ = 0.055;
inline constexpr double kKnobDiscRadius = 0.02, kKnobDiscTopZ = 0.03;
inline constexpr double kKnobMaxAngle = 1.6;

// Light switch: the lever's -x face is at kSwitchX + q - kSwitchLeverHalf (q the slide in
// [0, kSwitchTravel]), at y = kSwitchY +- kSwitchLeverHalfWidth, z in [kSwitchLeverBottomZ,
// kSwitchLeverTopZ].
inline constexpr double kSwitchX = 0.28, kSwitchY = 0.15;
inline constexpr double kSwitchLeverHalf = 0.005, kSwitchLeverHalfWidth = 0.015;
inline constexpr double kSwitchLeverBottomZ = 0.03, kSwitchLeverTopZ = 0.08;
inline constexpr double kSwitchTravel = 0.08;

// The scene's MJCF.
std::string BuildKitchenMjcf(const KitchenModelOptions& options = {});

}  // namespace spirl::envs::kitchen
