// `spirl draw-maze`: top-down SVG pictures of maze layouts with trajectories, either sampled
// episodes of a dataset (one panel per layout) or scripted-expert rollouts on one layout.

#include <cstdio>
#include <memory>
#include <string>

#include "cli/command_registry.h"
#include "collect/maze_collector.h"
#include "collect/maze_dataset_meta.h"
#include "collect/waypoint_controller.h"
#include "common/dataset/dataset_reader.h"
#include "common/io/atomic_file.h"
#include "envs/builtin_layouts.h"
#include "envs/maze_env.h"
#include "envs/maze_svg.h"
#include "envs/seeding.h"

namespace spirl::cli {
namespace {

struct DrawFlags {
  std::string out;
  std::string dataset;
  std::string layout;
  int panels = 4;
  int episodes = 10;
  int rollouts = 0;
  int max_steps = 2000;
  uint64_t seed = 0;
  envs::MazeSvgOptions svg;
};

// One panel per layout: the first `panels` layouts of the file, up to `episodes` each.
StatusOr<std::vector<envs::MazePanel>> DatasetPanels(const DrawFlags& flags) {
  SPIRL_ASSIGN_OR_RETURN(auto reader, dataset::DatasetReader::Open(flags.dataset));
  const dataset::DatasetHeader& header = reader->header();
  SPIRL_ASSIGN_OR_RETURN(envs::MazeGeneratorOptions maze, collect::MazeGeneratorFromHeader(header));
  int position = -1, goal = -1;
  for (const dataset::ObsPart& part : header.obs_parts) {
    if (part.name == "position" && part.size == 2) position = part.offset;
    if (part.name == "goal" && part.size == 2) goal = part.offset;
  }
  if (position < 0)
    return InvalidArgumentError(flags.dataset + ": observations have no 2-D 'position' part");
  std::vector<envs::MazePanel> panels;
  std::vector<int> reached;
  uint64_t current_layout = 0;
  dataset::Episode episode;
  while (true) {
    SPIRL_ASSIGN_OR_RETURN(bool more, reader->Next(&episode));
    if (!more) break;
    if (panels.empty() || episode.layout_id != current_layout) {
      if (static_cast<int>(panels.size()) == flags.panels) break;
      SPIRL_ASSIGN_OR_RETURN(envs::MazeLayout layout,
                             collect::CollectedLayout(maze, episode.layout_id));
      panels.push_back({std::move(layout), {}, ""});
      reached.push_back(0);
      current_layout = episode.layout_id;
    }
    envs::MazePanel& panel = panels.back();
    if (static_cast<int>(panel.trajectories.size()) >= flags.episodes) continue;
    envs::MazeTrajectory trajectory;
    trajectory.success = episode.success;
    for (int t = 0; t < episode.length(); ++t) {
      const auto obs = episode.observation(t, header.obs_dim);
      trajectory.xy.push_back(obs[position]);
      trajectory.xy.push_back(obs[position + 1]);
      if (goal >= 0) trajectory.goal = std::make_pair(obs[goal], obs[goal + 1]);
    }
    reached.back() += episode.success ? 1 : 0;
    panel.trajectories.push_back(std::move(trajectory));
  }
  if (panels.empty()) return InvalidArgumentError(flags.dataset + ": no episodes to draw");
  for (size_t i = 0; i < panels.size(); ++i) {
    panels[i].title = "layout " + std::to_string(i) + ": " + std::to_string(reached[i]) + "/" +
                      std::to_string(panels[i].trajectories.size()) + " episodes reached the goal";
  }
  return panels;
}

// The layout alone, or with scripted-expert rollouts from its start to its goal.
StatusOr<std::vector<envs::MazePanel>> LayoutPanel(const DrawFlags& flags) {
  SPIRL_ASSIGN_OR_RETURN(envs::MazeLayout resolved, envs::ResolveLayout(flags.layout));
  auto layout = std::make_shared<const envs::MazeLayout>(std::move(resolved));
  envs::MazePanel panel{*layout, {}, layout->name()};
  if (flags.rollouts > 0) {
    envs::MazeEnvOptions options;
    options.episode_length = flags.max_steps;
    SPIRL_ASSIGN_OR_RETURN(auto env, envs::MazeEnv::Create(layout, options));
    std::vector<float> obs(env->observation_spec().dim);
    int successes = 0;
    for (int i = 0; i < flags.rollouts; ++i) {
      const uint64_t seed = envs::DeriveSeed(flags.seed, static_cast<uint64_t>(i));
      env->Reset(seed, obs);
      collect::WaypointController expert(*layout, env->goal_cell(), {});
      std::mt19937_64 rng(seed);
      envs::MazeTrajectory trajectory;
      trajectory.goal = std::make_pair(env->goal_cell().col + 0.5f, env->goal_cell().row + 0.5f);
      trajectory.xy = {obs[0], obs[1]};
      envs::StepResult result;
      while (!result.done && !result.info.at_goal) {
        float action[2];
        expert.Act(env->x(), env->y(), env->vx(), env->vy(), rng, action);
        result = env->Step(action, obs);
        trajectory.xy.push_back(obs[0]);
        trajectory.xy.push_back(obs[1]);
      }
      trajectory.success = result.info.success;
      successes += trajectory.success;
      std::fprintf(stderr, "rollout %d: %s after %d steps\n", i,
                   trajectory.success ? "reached the goal" : "failed", result.info.step);
      panel.trajectories.push_back(std::move(trajectory));
    }
    panel.title += ": scripted expert, " + std::to_string(successes) + "/" +
                   std::to_string(flags.rollouts) + " reached the goal";
  }
  return std::vector<envs::MazePanel>{std::move(panel)};
}

int RunDraw(const DrawFlags& flags) {
  if (flags.dataset.empty() == flags.layout.empty()) {
    std::fprintf(stderr, "spirl draw-maze: give exactly one of --dataset or --layout\n");
    return kExitUsage;
  }
  auto panels = flags.dataset.empty() ? LayoutPanel(flags) : DatasetPanels(flags);
  if (!panels.ok()) {
    std::fprintf(stderr, "spirl draw-maze: %s\n", panels.status().ToString().c_str());
    return kExitFailure;
  }
  const std::string svg = envs::RenderMazeSvg(*panels, flags.svg);
  if (Status written = io::WriteFileAtomically(flags.out, svg); !written.ok()) {
    std::fprintf(stderr, "spirl draw-maze: %s\n", written.ToString().c_str());
    return kExitFailure;
  }
  std::printf("{\"out\":\"%s\",\"panels\":%zu,\"bytes\":%zu}\n", flags.out.c_str(), panels->size(),
              svg.size());
  return kExitOk;
}

std::function<int()> SetupDraw(CLI::App* app) {
  auto flags = std::make_shared<DrawFlags>();
  app->add_option("--out,-o", flags->out, "SVG file to write")->required();
  app->add_option("--dataset", flags->dataset, "Draw sampled episodes of this dataset file");
  app->add_option("--layout", flags->layout,
                  "Draw this layout: built-in name, random:RxC:SEED or a file");
  app->add_option("--panels", flags->panels, "Dataset: layouts to draw (one panel each)")
      ->capture_default_str();
  app->add_option("--episodes", flags->episodes, "Dataset: episodes per layout")
      ->capture_default_str();
  app->add_option("--rollouts", flags->rollouts, "Layout: scripted-expert rollouts start -> goal")
      ->capture_default_str();
  app->add_option("--max-steps", flags->max_steps, "Layout: steps per rollout")
      ->capture_default_str();
  app->add_option("--seed", flags->seed, "Layout: seed of the rollouts")->capture_default_str();
  app->add_option("--columns", flags->svg.columns, "Panels per row")->capture_default_str();
  app->add_option("--cell-pixels", flags->svg.cell_pixels, "Pixels per grid cell")
      ->capture_default_str();
  return [flags] { return RunDraw(*flags); };
}

}  // namespace

SPIRL_REGISTER_COMMAND(draw_maze, "draw-maze",
                       "Draw a maze layout with dataset episodes or rollouts (SVG)", 16, SetupDraw);

}  // namespace spirl::cli
