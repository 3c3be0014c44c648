#include "envs/builtin_layouts.h"

#include <cstdio>

#include "envs/maze_generator.h"

namespace spirl::envs {
namespace {

constexpr const char* kUMaze =
    "#####\n"
    "#S..#\n"
    "###.#\n"
    "#G..#\n"
    "#####\n";

constexpr const char* kDemo =
    "#########\n"
    "#S....#.#\n"
    "###.#.#.#\n"
    "#...#...#\n"
    "#.#####.#\n"
    "#...#...#\n"
    "#.#.#.###\n"
    "#.#....G#\n"
    "#########\n";

// `goal_fraction` > 0: a seeded start and a goal that fraction of the inner side of path
// away; 0: start and goal at the ends of the longest shortest path.
StatusOr<MazeLayout> Generated(int rows, int cols, uint64_t seed, const std::string& name,
                               MazeStyle style = MazeStyle::kCorridors, double goal_fraction = 0) {
  MazeGeneratorOptions options;
  options.rows = rows;
  options.cols = cols;
  options.style = style;
  options.start_goal_distance_fraction = goal_fraction;
  SPIRL_ASSIGN_OR_RETURN(MazeLayout layout, GenerateMaze(options, seed));
  layout.set_name(name);
  return layout;
}

}  // namespace

std::vector<std::string> BuiltinLayoutNames() {
  return {"umaze", "demo", "random20", "target40", "corridors40"};
}

StatusOr<MazeLayout> BuiltinLayout(const std::string& name) {
  if (name == "umaze") return MazeLayout::Parse(kUMaze, "umaze");
  if (name == "demo") return MazeLayout::Parse(kDemo, "demo");
  if (name == "random20") return Generated(20, 20, 1, "random20");
  if (name == "target40")
    return Generated(42, 42, kTargetMazeSeed, "target40", MazeStyle::kRooms,
                     kRoomsGoalDistanceFraction);
  if (name == "corridors40") return Generated(40, 40, kTargetMazeSeed, "corridors40");
  std::string names;
  for (const std::string& known : BuiltinLayoutNames())
    names += (names.empty() ? "" : ", ") + known;
  return NotFoundError("no built-in maze layout '" + name + "' (built-in: " + names + ")");
}

StatusOr<MazeLayout> ResolveLayout(const std::string& spec) {
  for (const std::string& known : BuiltinLayoutNames()) {
    if (spec == known) return BuiltinLayout(spec);
  }
  for (const char* prefix : {"random", "rooms", "corridors"}) {
    const std::string head = std::string(prefix) + ":";
    if (spec.rfind(head, 0) != 0) continue;
    int rows = 0, cols = 0;
    unsigned long long seed = 0;
    char tail = 0;
    if (std::sscanf(spec.c_str() + head.size(), "%dx%d:%llu%c", &rows, &cols, &seed, &tail) != 3) {
      return InvalidArgumentError("layout '" + spec + "': expected " + head +
                                  "ROWSxCOLS:SEED, e.g. " + head + "20x20:7");
    }
    if (head == "random:") return Generated(rows, cols, seed, spec);
    return Generated(rows, cols, seed, spec,
                     head == "rooms:" ? MazeStyle::kRooms : MazeStyle::kCorridors,
                     kRoomsGoalDistanceFraction);
  }
  return MazeLayout::Load(spec);
}

}  // namespace spirl::envs
