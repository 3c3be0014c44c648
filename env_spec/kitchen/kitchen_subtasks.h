#pragma once
// The kitchen's four subtasks, their names, and when each counts as done (its goal within
// tolerance), as pure functions of the objects' joint state so they can be checked on
// hand-set states. Pure functions; safe from any thread.

#include <array>
#include <string>
#include <vector>

#include "common/status.h"

namespace spirl::envs::kitchen {

// In the target task's order (the reference kitchen-mixed order).
enum class Subtask { kMicrowave = 0, kKettle = 1, kBurnerKnob = 2, kLightSwitch = 3 };
inline constexpr int kNumSubtasks = 4;
inline constexpr std::array<Subtask, kNumSubtasks> kAllSubtasks = {
    Subtask::kMicrowave, Subtask::kKettle, Subtask::kBurnerKnob, Subtask::kLightSwitch};

// "microwave", "kettle", "burner_knob", "light_switch".
const char* SubtaskName(Subtask subtask);
// kInvalidArgument naming the unknown name and the known ones.
StatusOr<Subtask> SubtaskFromName(const std::string& name);
// Comma-separated names, e.g. "microwave,kettle".
std::string SubtaskListString(const std::vector<Subtask>& subtasks);

// Goal tolerances; the defaults are the documented task (docs/kitchen.md).
struct SubtaskGoals {
  double microwave_angle = 0.6;  // rad the door is open at least (of 1.6)
  double kettle_xy = 0.04;       // m from the kettle's centre to the burner centre in x/y
  double kettle_rest_z = 0.01;   // m the centre may be above its resting height
  double kettle_speed = 0.1;     // m/s (linear) below which the kettle rests
  double kettle_upright = 0.95;  // cos of the tilt at least
  double knob_angle = 0.7;       // rad the knob is turned at least (of 1.6)
  double switch_travel = 0.05;   // m the switch lever slid at least (of 0.08)
};

// The objects' joint state that the goals read.
struct ObjectState {
  double door_angle = 0.0;                                // rad, 0 = closed
  double kettle_x = 0.0, kettle_y = 0.0, kettle_z = 0.0;  // centre, m
  double kettle_speed = 0.0;                              // linear, m/s
  double kettle_upright = 1.0;   // cos of the angle between the kettle's axis and +z
  double knob_angle = 0.0;       // rad, 0 = off
  double switch_position = 0.0;  // m, 0 = off
};

// Whether `subtask`'s goal holds in `state`.
bool SubtaskAtGoal(Subtask subtask, const ObjectState& state, const SubtaskGoals& goals);

}  // namespace spirl::envs::kitchen
