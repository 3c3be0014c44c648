#include "env_spec/block_stack/block_stack_mjcf.h"

#include <sstream>

namespace spirl::envs {

namespace {
// Distinct block colours (pictures only; the physics ignores them).
constexpr const char* kBlockColours[5] = {"0.9 0.25 0.2", "0.95 0.7 0.1", "0.2 0.7 0.3",
                                          "0.6 0.3 0.8", "0.2 0.75 0.85"};
}  // namespace

std::string BlockName(int i) { return "block" + std::to_string(i); }

std::string BuildBlockStackMjcf(const BlockStackModelOptions& o) {
  const double h = o.block_size / 2;
  const double finger_half_len = (kFingerTipDepth - 0.01) / 2;  // plates hang from the palm
  const double finger_y = kFingerInnerGap / 2 + kFingerThickness / 2;
  std::ostringstream x;
  x << "<mujoco model=\"block_stack\">\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"true\"/>\n"
    << "  <option timestep=\"" << o.timestep
    << "\" integrator=\"Euler\" cone=\"pyramidal\" gravity=\"0 0 -9.81\"/>\n"
    << "  <size njmax=\"" << 200 + 40 * o.num_blocks << "\" nconmax=\"" << 100 + 20 * o.num_blocks
    << "\"/>\n"
    << "  <default>\n"
    << "    <geom condim=\"3\" solref=\"0.01 1\" solimp=\"0.95 0.99 0.001\" friction=\"1 0.005 "
       "0.0001\"/>\n"
    << "  </default>\n"
    << "  <worldbody>\n"
    << "    <geom name=\"table\" type=\"plane\" size=\"2 2 0.1\" rgba=\"0.8 0.7 0.6 1\"/>\n"
    << "    <geom name=\"wall_left\" type=\"box\" pos=\"0 " << -(o.wall_y + 0.05)
    << " 0.5\" size=\"0.2 0.05 0.5\" rgba=\"0.5 0.5 0.5 0.2\"/>\n"
    << "    <geom name=\"wall_right\" type=\"box\" pos=\"0 " << (o.wall_y + 0.05)
    << " 0.5\" size=\"0.2 0.05 0.5\" rgba=\"0.5 0.5 0.5 0.2\"/>\n"
    << "    <geom name=\"ceiling\" type=\"box\" pos=\"0 0 1.05\" size=\"0.2 " << o.wall_y + 0.1
    << " 0.05\" rgba=\"0.5 0.5 0.5 0.1\"/>\n"
    << "    <body name=\"" << kGripperBody << "\" pos=\"0 0 0\">\n"
    << "      <joint name=\"" << kGripperJointY
    << "\" type=\"slide\" axis=\"0 1 0\" damping=\"25\"/>\n"
    << "      <joint name=\"" << kGripperJointZ
    << "\" type=\"slide\" axis=\"0 0 1\" damping=\"25\"/>\n"
    << "      <geom name=\"palm\" type=\"box\" size=\"0.03 0.07 0.005\" pos=\"0 0 -0.005\" "
       "mass=\"0.5\" rgba=\"0.3 0.3 0.8 1\"/>\n";
  for (int side = 0; side < 2; ++side) {
    const char* joint = side == 0 ? kFingerJointLeft : kFingerJointRight;
    const char* geom = side == 0 ? kFingerGeomLeft : kFingerGeomRight;
    const double sign = side == 0 ? -1.0 : 1.0;
    x << "      <body name=\"" << joint << "\" pos=\"0 " << sign * finger_y << " 0\">\n"
      << "        <joint name=\"" << joint << "\" type=\"slide\" axis=\"0 " << sign
      << " 0\" limited=\"true\" range=\"0 " << kFingerTravel << "\" damping=\"2\"/>\n"
      << "        <geom name=\"" << geom << "\" type=\"box\" size=\"0.025 " << kFingerThickness / 2
      << " " << finger_half_len << "\" pos=\"0 0 " << -(0.01 + finger_half_len)
      << "\" mass=\"0.05\" friction=\"2 0.005 0.0001\" "
      << "rgba=\"0.3 0.3 0.8 1\"/>\n"
      << "      </body>\n";
  }
  x << "    </body>\n";
  for (int i = 0; i < o.num_blocks; ++i) {
    const std::string name = BlockName(i);
    x << "    <body name=\"" << name << "\" pos=\"0 0 0\">\n"
      << "      <joint name=\"" << name << "_y\" type=\"slide\" axis=\"0 1 0\"/>\n"
      << "      <joint name=\"" << name << "_z\" type=\"slide\" axis=\"0 0 1\"/>\n"
      << "      <joint name=\"" << name << "_a\" type=\"hinge\" axis=\"1 0 0\"/>\n"
      << "      <geom name=\"" << name << "\" type=\"box\" size=\"" << h << " " << h << " " << h
      << "\" mass=\"" << o.block_mass << "\" rgba=\"" << kBlockColours[i % 5] << " 1\"/>\n"
      << "    </body>\n";
  }
  x << "  </worldbody>\n"
    << "  <equality>\n"
    << "    <joint joint1=\"" << kFingerJointRight << "\" joint2=\"" << kFingerJointLeft
    << "\" polycoef=\"0 1 0 0 0\"/>\n"
    << "  </equality>\n"
    << "  <actuator>\n"
    << "    <position joint=\"" << kGripperJointY
    << "\" kp=\"2000\" forcelimited=\"true\" forcerange=\"-60 60\"/>\n"
    << "    <position joint=\"" << kGripperJointZ
    << "\" kp=\"2000\" forcelimited=\"true\" forcerange=\"-60 60\"/>\n"
    << "    <position joint=\"" << kFingerJointLeft
    << "\" kp=\"400\" forcelimited=\"true\" forcerange=\"-8 8\"/>\n"
    << "  </actuator>\n"
    << "</mujoco>\n";
  return x.str();
}

}  // namespace spirl::envs
