#pragma once
// Named maze layouts built into the binary, and the one resolver every command uses to turn
// a layout argument into a layout: a built-in name, "random:ROWSxCOLS:SEED", or a file path.

#include <string>
#include <vector>

#include "actor/envs/maze_layout.h"
#include "common/status.h"

namespace spirl::actor {

// Seed of the 40 x 40 target layout; the collector never uses it for training layouts.
inline constexpr uint64_t kTargetMazeSeed = 20200917;

// Built-in names: "umaze" (5 x 5), "demo" (9 x 9, solvable by a short run), "random20"
// (a generated 20 x 20 training-like maze) and "target40" (the unseen 40 x 40 target task,
// start and goal at the ends of its longest shortest path).
std::vector<std::string> BuiltinLayoutNames();

// kNotFound (listing the names) for an unknown name.
StatusOr<MazeLayout> BuiltinLayout(const std::string& name);

// A built-in name, "random:ROWSxCOLS:SEED" (generated, start and goal far apart), or the
// path of a layout file. Errors name the argument.
StatusOr<MazeLayout> ResolveLayout(const std::string& spec);

}  // namespace spirl::actor
