#include "collect/maze_dataset_meta.h"

#include <cstdlib>
#include <memory>
#include <sstream>

namespace spirl::collect {

StatusOr<envs::MazeLayout> CollectedLayout(const envs::MazeGeneratorOptions& maze,
                                           uint64_t layout_id) {
  envs::MazeGeneratorOptions options = maze;
  options.place_start_goal = true;  // episodes pick their own; these make the layout complete
  return envs::GenerateMaze(options, layout_id);
}

dataset::DatasetHeader MazeDatasetHeader(const MazeCollectOptions& options) {
  // A throwaway environment gives the observation spec the episodes will have.
  auto layout = std::make_shared<const envs::MazeLayout>(envs::MazeLayout(3, 3));
  envs::MazeEnvOptions env_options = options.env;
  env_options.random_start_goal = true;
  auto env = envs::MazeEnv::Create(layout, env_options);
  SPIRL_CHECK(env.ok(), env.status().ToString());
  dataset::DatasetHeader header;
  header.domain = "maze";
  header.obs_dim = (*env)->observation_spec().dim;
  header.action_dim = (*env)->action_spec().dim;
  for (const ObsPart& part : (*env)->observation_spec().parts) {
    header.obs_parts.push_back({part.name, part.offset, part.size});
  }
  std::ostringstream line;
  line << "spirl collect maze rows=" << options.maze.rows << " cols=" << options.maze.cols
       << " style=" << envs::MazeStyleName(options.maze.style)
       << " loop_probability=" << options.maze.loop_probability
       << " edge_open_probability=" << options.maze.edge_open_probability
       << " seed=" << options.seed << " episodes=" << options.num_episodes
       << " episodes_per_layout=" << options.episodes_per_layout
       << " max_steps=" << options.max_steps << " min_steps=" << options.min_steps
       << " goal_distance=" << options.min_goal_distance << ".." << options.max_goal_distance
       << " goal_tolerance=" << options.goal_tolerance << " kp=" << options.controller.kp
       << " kd=" << options.controller.kd
       << " waypoint_radius=" << options.controller.waypoint_radius
       << " action_noise=" << options.controller.action_noise
       << " wall_rays=" << options.env.num_wall_rays
       << " wall_ray_range=" << options.env.wall_ray_range;
  if (options.env.local_map_radius > 0)
    line << " local_map_radius=" << options.env.local_map_radius;
  line << " layout_id=generator_seed";
  header.generator = line.str();
  return header;
}

StatusOr<envs::MazeGeneratorOptions> MazeGeneratorFromHeader(const dataset::DatasetHeader& header) {
  if (header.domain != "maze")
    return InvalidArgumentError("dataset domain is '" + header.domain + "', not maze");
  envs::MazeGeneratorOptions maze;
  std::istringstream tokens(header.generator);
  std::string token;
  int found = 0;
  while (tokens >> token) {
    const size_t eq = token.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = token.substr(0, eq), value = token.substr(eq + 1);
    if (key == "rows") maze.rows = std::atoi(value.c_str()), ++found;
    if (key == "cols") maze.cols = std::atoi(value.c_str()), ++found;
    if (key == "loop_probability") maze.loop_probability = std::atof(value.c_str());
    if (key == "style") {
      SPIRL_ASSIGN_OR_RETURN(maze.style, envs::ParseMazeStyle(value));
    }
    if (key == "edge_open_probability") maze.edge_open_probability = std::atof(value.c_str());
  }
  if (found < 2)
    return InvalidArgumentError("dataset generator line names no maze size: '" + header.generator +
                                "'");
  return maze;
}

}  // namespace spirl::collect
