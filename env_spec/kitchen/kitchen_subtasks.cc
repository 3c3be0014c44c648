#include "env_spec/kitchen/kitchen_subtasks.h"

#include <cmath>

#include "env_spec/kitchen/kitchen_mjcf.h"

namespace spirl::envs::kitchen {

const char* SubtaskName(Subtask subtask) {
  switch (subtask) {
    case Subtask::kMicrowave:
      return "microwave";
    case Subtask::kKettle:
      return "kettle";
    case Subtask::kBurnerKnob:
      return "burner_knob";
    case Subtask::kLightSwitch:
      return "light_switch";
  }
  return "unknown";
}

StatusOr<Subtask> SubtaskFromName(const std::string& name) {
  for (Subtask s : kAllSubtasks)
    if (name == SubtaskName(s)) return s;
  return InvalidArgumentError("unknown kitchen subtask \"" + name +
                              "\" (known: microwave, kettle, burner_knob, light_switch)");
}

std::string SubtaskListString(const std::vector<Subtask>& subtasks) {
  std::string out;
  for (Subtask s : subtasks) {
    if (!out.empty()) out += ",";
    out += SubtaskName(s);
  }
  return out;
}

bool SubtaskAtGoal(Subtask subtask, const ObjectState& s, const SubtaskGoals& g) {
  switch (subtask) {
    case Subtask::kMicrowave:
      return s.door_angle >= g.microwave_angle;
    case Subtask::kKettle:
      return std::hypot(s.kettle_x - kBurnerX, s.kettle_y - kBurnerY) <= g.kettle_xy &&
             std::abs(s.kettle_z - kKettleRestZ) <= g.kettle_rest_z &&
             s.kettle_speed <= g.kettle_speed && s.kettle_upright >= g.kettle_upright;
    case Subtask::kBurnerKnob:
      return s.knob_angle >= g.knob_angle;
    case Subtask::kLightSwitch:
      return s.switch_position >= g.switch_travel;
  }
  return false;
}

}  // namespace spirl::envs::kitchen
