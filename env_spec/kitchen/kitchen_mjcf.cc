#include "env_spec/kitchen/kitchen_mjcf.h"

#include <sstream>

namespace spirl::envs::kitchen {
namespace {

// Contact classes (see the header): contype / conaffinity attributes.
constexpr const char* kStatic = "contype=\"1\" conaffinity=\"6\"";
constexpr const char* kFixturePart = "contype=\"8\" conaffinity=\"6\"";
constexpr const char* kKettle = "contype=\"4\" conaffinity=\"11\"";
constexpr const char* kGripper = "contype=\"2\" conaffinity=\"13\"";
constexpr const char* kVisual = "contype=\"0\" conaffinity=\"0\"";

}  // namespace

std::string BuildKitchenMjcf(const KitchenModelOptions& o) {
  const double finger_half_len = (kFingerTipDepth - 0.01) / 2;
  const double finger_x = kFingerInnerGap / 2 + kFingerThickness / 2;
  const double door_half = kDoorWidth / 2;
  const double door_half_h = (kDoorTopZ - 0.01) / 2;
  const double kettle_body_mass = 0.85 * o.kettle_mass;
  const double post_half_h = (kKettleHandleZ - kKettleRestZ) / 2;
  std::ostringstream x;
  x << "<mujoco model=\"kitchen\">\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"true\"/>\n"
    << "  <option timestep=\"" << o.timestep
    << "\" integrator=\"Euler\" cone=\"pyramidal\" gravity=\"0 0 -9.81\"/>\n"
    << "  <size njmax=\"400\" nconmax=\"150\"/>\n"
    << "  <default>\n"
    << "    <geom condim=\"3\" solref=\"0.01 1\" solimp=\"0.95 0.99 0.001\" "
       "friction=\"1 0.005 0.0001\"/>\n"
    << "  </default>\n"
    << "  <worldbody>\n"
    // Counter, walls.
    << "    <geom name=\"counter\" type=\"plane\" size=\"1 1 0.1\" rgba=\"0.85 0.8 0.7 1\" "
    << kStatic << "/>\n"
    << "    <geom name=\"wall_xn\" type=\"box\" pos=\"" << -(kWallX + 0.02) << " 0 0.25\" "
    << "size=\"0.02 " << kWallY + 0.04 << " 0.25\" rgba=\"0.6 0.6 0.6 0.15\" " << kStatic << "/>\n"
    << "    <geom name=\"wall_xp\" type=\"box\" pos=\"" << kWallX + 0.02 << " 0 0.25\" "
    << "size=\"0.02 " << kWallY + 0.04 << " 0.25\" rgba=\"0.6 0.6 0.6 0.15\" " << kStatic << "/>\n"
    << "    <geom name=\"wall_yn\" type=\"box\" pos=\"0 " << -(kWallY + 0.02) << " 0.25\" "
    << "size=\"" << kWallX << " 0.02 0.25\" rgba=\"0.6 0.6 0.6 0.15\" " << kStatic << "/>\n"
    << "    <geom name=\"wall_yp\" type=\"box\" pos=\"0 " << kWallY + 0.02 << " 0.25\" "
    << "size=\"" << kWallX << " 0.02 0.25\" rgba=\"0.6 0.6 0.6 0.15\" " << kStatic
    << "/>\n"
    // Burners (visual discs): the kettle's target and the knob's burner.
    << "    <geom name=\"burner_target\" type=\"cylinder\" pos=\"" << kBurnerX << " " << kBurnerY
    << " 0.001\" size=\"0.065 0.001\" rgba=\"0.25 0.25 0.25 1\" " << kVisual << "/>\n"
    << "    <geom name=\"burner_knob_ring\" type=\"cylinder\" pos=\"" << kKnobX << " "
    << kKnobY + 0.12 << " 0.001\" size=\"0.055 0.001\" rgba=\"0.25 0.25 0.25 1\" " << kVisual
    << "/>\n"
    // Microwave cabinet.
    << "    <geom name=\"microwave\" type=\"box\" pos=\"" << kDoorHingeX + door_half << " "
    << kDoorHingeY + 0.005 + 0.11 << " 0.12\" size=\"" << door_half << " 0.11 0.12\" "
    << "rgba=\"0.75 0.75 0.78 1\" " << kStatic
    << "/>\n"
    // Knob base and switch rail.
    << "    <geom name=\"knob_base\" type=\"cylinder\" pos=\"" << kKnobX << " " << kKnobY
    << " 0.005\" size=\"0.03 0.005\" rgba=\"0.3 0.3 0.3 1\" " << kStatic << "/>\n"
    << "    <geom name=\"switch_rail\" type=\"box\" pos=\"" << kSwitchX + 0.05 << " " << kSwitchY
    << " 0.01\" size=\"0.07 0.02 0.01\" rgba=\"0.9 0.9 0.85 1\" " << kStatic
    << "/>\n"
    // End effector.
    << "    <body name=\"" << kEeBody << "\" pos=\"0 0 0\">\n"
    << "      <joint name=\"" << kEeJointX << "\" type=\"slide\" axis=\"1 0 0\" damping=\"40\"/>\n"
    << "      <joint name=\"" << kEeJointY << "\" type=\"slide\" axis=\"0 1 0\" damping=\"40\"/>\n"
    << "      <joint name=\"" << kEeJointZ << "\" type=\"slide\" axis=\"0 0 1\" damping=\"40\"/>\n"
    << "      <geom name=\"palm\" type=\"box\" size=\"0.022 0.015 0.005\" pos=\"0 0 -0.005\" "
    << "mass=\"0.5\" rgba=\"0.3 0.3 0.8 1\" " << kGripper << "/>\n";
  for (int side = 0; side < 2; ++side) {
    const char* joint = side == 0 ? kFingerJointLeft : kFingerJointRight;
    const double sign = side == 0 ? -1.0 : 1.0;
    x << "      <body name=\"" << joint << "\" pos=\"" << sign * finger_x << " 0 0\">\n"
      << "        <joint name=\"" << joint << "\" type=\"slide\" axis=\"" << sign
      << " 0 0\" limited=\"true\" range=\"0 " << kFingerTravel
      << "\" damping=\"1\" solreflimit=\"0.004 1\" solimplimit=\"0.95 0.99 0.001\"/>\n"
      << "        <geom name=\"" << joint << "\" type=\"box\" size=\"" << kFingerThickness / 2
      << " " << kFingerHalfWidth << " " << finger_half_len << "\" pos=\"0 0 "
      << -(0.01 + finger_half_len) << "\" mass=\"0.05\" condim=\"4\" friction=\"3 0.02 0.0001\" "
      << "rgba=\"0.3 0.3 0.8 1\" " << kGripper << "/>\n"
      << "      </body>\n";
  }
  x << "    </body>\n"
    // Microwave door: the body frame sits on the hinge line; the closed door runs along +x.
    << "    <body name=\"microwave_door\" pos=\"" << kDoorHingeX << " " << kDoorHingeY << " 0\">\n"
    << "      <joint name=\"" << kDoorJoint << "\" type=\"hinge\" axis=\"0 0 -1\" limited=\"true\" "
    << "range=\"0 " << kDoorMaxAngle << "\" damping=\"0.3\" armature=\"0.01\"/>\n"
    << "      <geom name=\"door\" type=\"box\" pos=\"" << door_half << " -0.005 "
    << 0.01 + door_half_h << "\" size=\"" << door_half << " 0.005 " << door_half_h
    << "\" mass=\"0.5\" rgba=\"0.2 0.2 0.25 1\" " << kFixturePart << "/>\n"
    << "      <geom name=\"door_handle_arm\" type=\"box\" pos=\"" << kHandleAlong << " "
    << -(0.01 + kHandleStandoff) / 2 << " " << kHandleBottomZ << "\" size=\"0.004 "
    << (kHandleStandoff - 0.01) / 2 << " 0.004\" mass=\"0.01\" "
    << "rgba=\"0.7 0.7 0.7 1\" " << kFixturePart << "/>\n"
    << "      <geom name=\"door_handle\" type=\"capsule\" fromto=\"" << kHandleAlong << " "
    << -kHandleStandoff << " " << kHandleBottomZ << " " << kHandleAlong << " " << -kHandleStandoff
    << " " << kHandleTopZ << "\" size=\"" << kHandleRadius
    << "\" mass=\"0.02\" rgba=\"0.8 0.8 0.8 1\" " << kFixturePart << "/>\n"
    << "    </body>\n"
    // Kettle.
    << "    <body name=\"" << kKettleBody << "\" pos=\"" << kKettleStartX << " " << kKettleStartY
    << " " << kKettleRestZ << "\">\n"
    << "      <freejoint name=\"" << kKettleJoint << "\"/>\n"
    << "      <geom name=\"kettle_body\" type=\"cylinder\" size=\"" << kKettleRadius << " "
    << kKettleRestZ << "\" mass=\"" << kettle_body_mass << "\" rgba=\"0.85 0.3 0.2 1\" " << kKettle
    << "/>\n"
    << "      <geom name=\"kettle_spout\" type=\"capsule\" fromto=\"" << kKettleRadius - 0.01
    << " 0 0.0 " << kKettleRadius + 0.03 << " 0 0.04\" size=\"0.008\" mass=\"0.001\" "
    << "rgba=\"0.85 0.3 0.2 1\" " << kVisual << "/>\n";
  for (int side = 0; side < 2; ++side) {
    const double y = side == 0 ? -0.04 : 0.04;
    x << "      <geom name=\"kettle_post" << side << "\" type=\"box\" pos=\"0 " << y << " "
      << kKettleRestZ + post_half_h << "\" size=\"0.005 0.005 " << post_half_h << "\" mass=\""
      << 0.05 * o.kettle_mass << "\" rgba=\"0.2 0.2 0.2 1\" " << kKettle << "/>\n";
  }
  // A flat-faced bar: the plates hold it rigidly (a round bar would pivot between them).
  x << "      <geom name=\"kettle_handle\" type=\"box\" pos=\"0 0 " << kKettleHandleZ
    << "\" size=\"" << kHandleRadius << " 0.045 " << kHandleRadius << "\" mass=\""
    << 0.05 * o.kettle_mass << "\" rgba=\"0.2 0.2 0.2 1\" " << kKettle << "/>\n"
    << "    </body>\n"
    // Burner knob: body frame on the axis at the base's top.
    << "    <body name=\"burner_knob\" pos=\"" << kKnobX << " " << kKnobY << " 0.01\">\n"
    << "      <joint name=\"" << kKnobJoint << "\" type=\"hinge\" axis=\"0 0 1\" limited=\"true\" "
    << "range=\"0 " << kKnobMaxAngle << "\" damping=\"0.02\" armature=\"0.001\"/>\n"
    << "      <geom name=\"knob_disc\" type=\"cylinder\" pos=\"0 0 " << (kKnobDiscTopZ - 0.01) / 2
    << "\" size=\"" << kKnobDiscRadius << " " << (kKnobDiscTopZ - 0.01) / 2
    << "\" mass=\"0.03\" rgba=\"0.9 0.9 0.9 1\" " << kFixturePart << "/>\n"
    << "      <geom name=\"knob_fin\" type=\"box\" pos=\"0 " << -kKnobFinLength / 2 << " "
    << (kKnobFinBottomZ + kKnobFinTopZ) / 2 - 0.01 << "\" size=\"" << kKnobFinHalf << " "
    << kKnobFinLength / 2 << " " << (kKnobFinTopZ - kKnobFinBottomZ) / 2
    << "\" mass=\"0.01\" rgba=\"0.9 0.6 0.1 1\" " << kFixturePart << "/>\n"
    << "    </body>\n"
    // Light switch: slider on the rail, lever on the slider.
    << "    <body name=\"light_switch\" pos=\"" << kSwitchX << " " << kSwitchY << " 0.02\">\n"
    << "      <joint name=\"" << kSwitchJoint << "\" type=\"slide\" axis=\"1 0 0\" "
    << "limited=\"true\" range=\"0 " << kSwitchTravel << "\" damping=\"2\" armature=\"0.01\"/>\n"
    << "      <geom name=\"switch_slider\" type=\"box\" pos=\"0 0 0.005\" size=\"0.015 0.018 "
       "0.005\" mass=\"0.03\" rgba=\"0.5 0.5 0.5 1\" "
    << kFixturePart << "/>\n"
    << "      <geom name=\"switch_lever\" type=\"box\" pos=\"0 0 "
    << (kSwitchLeverBottomZ + kSwitchLeverTopZ) / 2 - 0.02 << "\" size=\"" << kSwitchLeverHalf
    << " " << kSwitchLeverHalfWidth << " " << (kSwitchLeverTopZ - kSwitchLeverBottomZ) / 2
    << "\" mass=\"0.02\" rgba=\"0.95 0.85 0.2 1\" " << kFixturePart << "/>\n"
    << "    </body>\n"
    << "  </worldbody>\n"
    << "  <equality>\n"
    << "    <joint joint1=\"" << kFingerJointRight << "\" joint2=\"" << kFingerJointLeft
    << "\" polycoef=\"0 1 0 0 0\"/>\n"
    << "  </equality>\n"
    << "  <actuator>\n"
    << "    <position joint=\"" << kEeJointX
    << "\" kp=\"2000\" forcelimited=\"true\" forcerange=\"-40 40\"/>\n"
    << "    <position joint=\"" << kEeJointY
    << "\" kp=\"2000\" forcelimited=\"true\" forcerange=\"-40 40\"/>\n"
    << "    <position joint=\"" << kEeJointZ
    << "\" kp=\"2000\" forcelimited=\"true\" forcerange=\"-40 40\"/>\n"
    << "    <position joint=\"" << kFingerJointLeft
    << "\" kp=\"1000\" forcelimited=\"true\" forcerange=\"-15 15\"/>\n"
    << "  </actuator>\n"
    << "</mujoco>\n";
  return x.str();
}

}  // namespace spirl::envs::kitchen
