#pragma once
// MJCF for the planar block-stacking scene (the gripper works in the y-z plane): a table
// plane at z = 0, side walls at y = +-wall_y that catch blocks, a gripper base on two slide
// joints (y, z) with position servos, two finger plates on coupled slide joints driven by
// one position servo, and N 5 cm cubes of 0.1 kg on planar joints (slide y, slide z, hinge
// x). Physics per the feasibility study for MuJoCo 2.2.2: Euler, dt 0.002, pyramidal cone,
// condim 3, contact solref "0.01 1", solimp "0.95 0.99 0.001", finger friction 2, block
// friction 1, base servos kp 2000 / force limit 60 N / damping 25, fingers kp 400 / force
// limit 8 N. Gravity on the gripper is cancelled by the environment (qfrc_applied), as
// 2.2.2 has no gravcomp.

#include <string>

namespace spirl::envs {

// Geometry of the scene; every length in metres.
struct BlockStackModelOptions {
  int num_blocks = 11;
  double block_size = 0.05;  // cube edge
  double block_mass = 0.1;   // kg
  double wall_y = 0.8;       // side walls' inner faces at y = +-wall_y
  double timestep = 0.002;
};

// Names and fixed dimensions the environment relies on.
inline constexpr const char* kGripperBody = "gripper";
inline constexpr const char* kGripperJointY = "gripper_y";
inline constexpr const char* kGripperJointZ = "gripper_z";
inline constexpr const char* kFingerJointLeft = "finger_left";
inline constexpr const char* kFingerJointRight = "finger_right";
inline constexpr const char* kFingerGeomLeft = "finger_left";
inline constexpr const char* kFingerGeomRight = "finger_right";
// Actuator order in the model: base y servo, base z servo, finger servo.
inline constexpr int kActuatorY = 0, kActuatorZ = 1, kActuatorFingers = 2;
// Finger plates: inner faces at y = +-(kFingerInnerGap / 2 + q) from the base, q the finger
// joint position in [0, kFingerTravel]; plates reach kFingerTipDepth below the base origin.
inline constexpr double kFingerInnerGap = 0.004;
inline constexpr double kFingerTravel = 0.05;
inline constexpr double kFingerThickness = 0.01;
inline constexpr double kFingerTipDepth = 0.08;
// Name of block i's body and of its joints ("block3", "block3_y", "block3_z", "block3_a").
std::string BlockName(int i);

// The scene's MJCF (no free joints; block i's qpos are its world y, z and angle about x).
std::string BuildBlockStackMjcf(const BlockStackModelOptions& options);

}  // namespace spirl::envs
