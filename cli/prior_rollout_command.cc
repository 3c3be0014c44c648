// `spirl prior-rollout RUN_DIR`: judges a pretrained skill prior with no RL, by executing
// prior-sampled skills in a maze against random actions and random skills (see
// train/prior_rollout.h). Prints a table, a JSON line, and writes an SVG.

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "cli/command_registry.h"
#include "common/io/atomic_file.h"
#include "common/model/skill_model_io.h"
#include "env_spec/maze_env_config.h"
#include "envs/builtin_layouts.h"
#include "train/prior_rollout.h"

namespace spirl::cli {
namespace {

struct PriorRolloutFlags {
  std::string run_dir;
  std::vector<std::string> layouts = {"target40"};
  std::string out;
  int goal_distance = 0;
  bool layout_goal = false;
  train::PriorRolloutOptions options;
};

// The maze options the model's prior needs: a "local_map" of the radius its input size
// implies (the other parts at their defaults).
StatusOr<envs::MazeEnvOptions> EnvOptionsFor(const proto::SkillModelSpec& spec) {
  envs::MazeEnvOptions options;
  bool wants_map = false;
  for (const std::string& part : spec.model().prior_obs_parts()) wants_map |= part == "local_map";
  if (!wants_map) return options;
  const ObsSpec base = envs::MazeObservationSpec(options);
  int others = 0;
  for (const std::string& part : spec.model().prior_obs_parts()) {
    if (part == "local_map") continue;
    const ObsPart* p = base.Find(part);
    if (p == nullptr)
      return InvalidArgumentError("the prior reads an unknown maze part '" + part + "'");
    others += p->size;
  }
  const int cells = static_cast<int>(spec.prior_input_dim()) - others;
  for (int r = 1; r <= 16; ++r) {
    if ((2 * r + 1) * (2 * r + 1) == cells) {
      options.local_map_radius = r;
      return options;
    }
  }
  return InvalidArgumentError("the prior's input size " + std::to_string(spec.prior_input_dim()) +
                              " leaves " + std::to_string(cells) +
                              " values for its local_map, not a (2r + 1)^2 grid");
}

int RunPriorRollout(const PriorRolloutFlags& flags) {
  auto loaded = model::LoadSkillModel(flags.run_dir);
  if (!loaded.ok()) {
    std::fprintf(stderr, "spirl prior-rollout: %s\n", loaded.status().ToString().c_str());
    return kExitFailure;
  }
  if (loaded->spec.domain() != "maze") {
    std::fprintf(
        stderr,
        "spirl prior-rollout: the skill model was trained on domain '%s'; only maze is supported\n",
        loaded->spec.domain().c_str());
    return kExitUsage;
  }
  auto env_options = EnvOptionsFor(loaded->spec);
  if (!env_options.ok()) {
    std::fprintf(stderr, "spirl prior-rollout: %s\n", env_options.status().ToString().c_str());
    return kExitFailure;
  }
  train::PriorRolloutOptions options = flags.options;
  if (flags.layout_goal && flags.goal_distance > 0) {
    std::fprintf(stderr,
                 "spirl prior-rollout: --layout-goal and --goal-distance exclude each other\n");
    return kExitUsage;
  }
  if (flags.layout_goal) options.goal = train::RolloutGoal::kLayout;
  if (flags.goal_distance > 0) {
    options.goal = train::RolloutGoal::kAtDistance;
    options.goal_distance = flags.goal_distance;
  }
  const bool with_goal = options.goal != train::RolloutGoal::kNone;
  std::vector<envs::MazePanel> panels;
  std::printf("%-22s %-15s %9s %9s %14s %10s %14s%s\n", "layout", "policy", "travel", "reach",
              "cells visited", "coverage", "wall hits/100",
              with_goal ? "  goal reached  steps to goal  goal cells" : "");
  std::string json = "{\"episodes\":" + std::to_string(options.episodes) +
                     ",\"steps\":" + std::to_string(options.steps) + ",\"goal\":\"" +
                     (options.goal == train::RolloutGoal::kNone     ? "none"
                      : options.goal == train::RolloutGoal::kLayout ? "layout"
                                                                    : "distance") +
                     "\"" +
                     (options.goal == train::RolloutGoal::kAtDistance
                          ? ",\"goal_distance\":" + std::to_string(options.goal_distance)
                          : std::string()) +
                     ",\"layouts\":{";
  int rows = 0;
  for (size_t l = 0; l < flags.layouts.size(); ++l) {
    auto layout = envs::ResolveLayout(flags.layouts[l]);
    if (!layout.ok()) {
      std::fprintf(stderr, "spirl prior-rollout: %s\n", layout.status().ToString().c_str());
      return kExitUsage;
    }
    rows = std::max(rows, layout->rows());
    auto stats =
        train::RunPriorRollouts(loaded->model.get(), *layout, *env_options, options, &panels);
    if (!stats.ok()) {
      std::fprintf(stderr, "spirl prior-rollout: %s\n", stats.status().ToString().c_str());
      return kExitFailure;
    }
    json += (l > 0 ? ",\"" : "\"") + flags.layouts[l] + "\":{";
    for (size_t i = 0; i < stats->size(); ++i) {
      const train::RolloutStats& s = (*stats)[i];
      std::printf("%-22s %-15s %9.1f %9.2f %14.1f %10.4f %14.2f", flags.layouts[l].c_str(),
                  train::RolloutPolicyName(s.policy), s.path_length, s.displacement,
                  s.cells_visited, s.coverage, s.wall_hits_per_100);
      if (with_goal)
        std::printf("  %12.3f  %13.0f  %10.1f", s.goal_reached, s.steps_to_goal, s.goal_path_cells);
      std::printf("\n");
      char buf[384];
      std::snprintf(
          buf, sizeof(buf),
          "%s\"%s\":{\"travel\":%.2f,\"reach\":%.3f,\"cells_visited\":%.2f,\"coverage\":%.5f,"
          "\"wall_hits_per_100\":%.3f",
          i > 0 ? "," : "", train::RolloutPolicyName(s.policy), s.path_length, s.displacement,
          s.cells_visited, s.coverage, s.wall_hits_per_100);
      json += buf;
      if (with_goal) {
        std::snprintf(buf, sizeof(buf),
                      ",\"goal_reached\":%.4f,\"steps_to_goal\":%.1f,\"goal_path_cells\":%.2f",
                      s.goal_reached, s.steps_to_goal, s.goal_path_cells);
        json += buf;
      }
      json += "}";
    }
    json += "}";
  }
  json += "}}";
  const std::string out = flags.out.empty() ? flags.run_dir + "/prior_rollouts.svg" : flags.out;
  envs::MazeSvgOptions svg;
  svg.columns = 3;
  svg.cell_pixels = rows > 25 ? 10 : 16;
  if (Status s = io::WriteFileAtomically(out, envs::RenderMazeSvg(panels, svg)); !s.ok()) {
    std::fprintf(stderr, "spirl prior-rollout: %s\n", s.ToString().c_str());
    return kExitFailure;
  }
  std::fprintf(stderr, "wrote %s\n", out.c_str());
  std::printf("%s\n", json.c_str());
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    prior_rollout, "prior-rollout",
    "Execute prior-sampled skills in a maze with no RL, against random actions and random z", 21,
    [](CLI::App* app) {
      auto flags = std::make_shared<PriorRolloutFlags>();
      app->add_option("run_dir", flags->run_dir,
                      "A `spirl pretrain` run directory (holds skill_model.*)")
          ->required()
          ->check(CLI::ExistingDirectory);
      app->add_option("--layout", flags->layouts,
                      "Maze: a built-in name, random:ROWSxCOLS:SEED, rooms:ROWSxCOLS:SEED or a "
                      "layout file; repeat for several")
          ->capture_default_str();
      app->add_option("--goal-distance", flags->goal_distance,
                      "Give each episode a random start and a goal this many cells of path away, "
                      "and count how often each policy reaches it (0: no goal)")
          ->check(CLI::Range(0, 100000));
      app->add_flag("--layout-goal", flags->layout_goal,
                    "Start every episode at the layout's S and count how often G is reached "
                    "(the downstream task's exploration)");
      app->add_option("--episodes", flags->options.episodes, "Episodes per policy")
          ->capture_default_str()
          ->check(CLI::Range(1, 100000));
      app->add_option("--steps", flags->options.steps, "Low-level steps per episode")
          ->capture_default_str()
          ->check(CLI::Range(1, 1000000));
      app->add_option("--seed", flags->options.seed, "Seed of starts and skill samples")
          ->capture_default_str();
      app->add_option("--persistence", flags->options.persistence_candidates,
                      "Also roll out the prior with momentum (a diagnostic, not SPiRL): of this "
                      "many prior samples per skill, the one nearest the previous skill (0: off)")
          ->capture_default_str()
          ->check(CLI::Range(0, 1024));
      app->add_option("--out", flags->out, "SVG picture (default RUN_DIR/prior_rollouts.svg)");
      return [flags] { return RunPriorRollout(*flags); };
    });

}  // namespace spirl::cli
