#include "env_spec/maze_mjcf.h"

#include <cstdio>

namespace spirl::envs {
namespace {

// Everything but the walls; `walls` is spliced into the worldbody.
std::string Document(const std::string& walls) {
  std::string xml =
      "<mujoco model=\"spirl_point_maze\">\n"
      "  <compiler inertiafromgeom=\"true\" angle=\"radian\" coordinate=\"local\"/>\n"
      "  <option timestep=\"0.01\" gravity=\"0 0 0\" iterations=\"20\" integrator=\"Euler\"/>\n"
      "  <default>\n"
      "    <joint damping=\"1\" limited=\"false\"/>\n"
      "    <geom friction=\".5 .1 .1\" density=\"1000\" margin=\"0.002\" condim=\"1\"\n"
      "          contype=\"2\" conaffinity=\"1\"/>\n"
      "  </default>\n"
      "  <worldbody>\n"
      "    <body name=\"particle\" pos=\"0 0 0\">\n"
      "      <geom name=\"particle_geom\" type=\"sphere\" size=\"0.1\" contype=\"1\" "
      "conaffinity=\"0\"/>\n"
      "      <joint name=\"ball_x\" type=\"slide\" pos=\"0 0 0\" axis=\"1 0 0\"/>\n"
      "      <joint name=\"ball_y\" type=\"slide\" pos=\"0 0 0\" axis=\"0 1 0\"/>\n"
      "    </body>\n";
  xml += walls;
  xml +=
      "  </worldbody>\n"
      "  <actuator>\n"
      "    <motor joint=\"ball_x\" ctrlrange=\"-1 1\" ctrllimited=\"true\" gear=\"100\"/>\n"
      "    <motor joint=\"ball_y\" ctrlrange=\"-1 1\" ctrllimited=\"true\" gear=\"100\"/>\n"
      "  </actuator>\n"
      "</mujoco>\n";
  return xml;
}

}  // namespace

std::string BuildFullMazeMjcf(const MazeLayout& layout) {
  std::string walls;
  char line[160];
  for (int r = 0; r < layout.rows(); ++r) {
    for (int c = 0; c < layout.cols(); ++c) {
      if (!layout.IsWall(r, c)) continue;
      std::snprintf(
          line, sizeof(line),
          "    <geom name=\"wall_%d_%d\" type=\"box\" pos=\"%d.5 %d.5 0\" size=\"0.5 0.5 0.2\"/>\n",
          r, c, c, r);
      walls += line;
    }
  }
  return Document(walls);
}

std::string BuildLocalWallMazeMjcf() {
  std::string walls;
  char line[200];
  for (int slot = 0; slot < kLocalWallSlots; ++slot) {
    double xyz[3];
    ParkedSlotPosition(slot, xyz);
    std::snprintf(line, sizeof(line),
                  "    <body name=\"wall_slot_%d\" mocap=\"true\" pos=\"%g %g %g\">\n"
                  "      <geom type=\"box\" size=\"0.5 0.5 0.2\"/>\n"
                  "    </body>\n",
                  slot, xyz[0], xyz[1], xyz[2]);
    walls += line;
  }
  return Document(walls);
}

}  // namespace spirl::envs
