#pragma once
// Named maze layouts built into the binary, and the one resolver every command uses to turn
// a layout argument into a layout: a built-in name, "random:ROWSxCOLS:SEED", or a file path.

#include <string>
#include <vector>

#include "common/status.h"
#include "env_spec/maze_layout.h"

namespace spirl::envs {

// Seed of the 40 x 40 target layout; the collector never uses it for training layouts.
inline constexpr uint64_t kTargetMazeSeed = 20200917;

// Start-goal path distance of generated rooms layouts, as a fraction of the inner side: 40
// cells at 40 x 40, beyond the dataset's 6..25-cell episodes. The reference's target,
// (10, 24) -> (18, 8) in its 40 x 40 rooms layout, is 18 cells apart in a straight line and
// its path detours through doors; see docs/results.md for how this distance was chosen.
inline constexpr double kRoomsGoalDistanceFraction = 1.0;

// Built-in names: "umaze" (5 x 5), "demo" (9 x 9, solvable by a short run), "random20"
// (a generated 20 x 20 corridor maze), "target40" (the unseen target task: a 40 x 40 rooms
// layout in D4RL's style inside its outer wall, start and goal 40 cells of path apart) and
// "corridors40" (a 40 x 40 corridor maze, start and goal at the ends of its longest
// shortest path; the target of the project's first attempt, kept to reproduce it).
std::vector<std::string> BuiltinLayoutNames();

// kNotFound (listing the names) for an unknown name.
StatusOr<MazeLayout> BuiltinLayout(const std::string& name);

// A built-in name, "random:ROWSxCOLS:SEED" (corridors, start and goal at the ends of the
// longest shortest path), "rooms:ROWSxCOLS:SEED" (rooms) or "corridors:ROWSxCOLS:SEED"
// (corridors with loops) with a seeded start and a goal kRoomsGoalDistanceFraction of the
// inner side of path away (sizes include the outer wall), or the path of a layout file.
// Errors name the argument.
StatusOr<MazeLayout> ResolveLayout(const std::string& spec);

}  // namespace spirl::envs
