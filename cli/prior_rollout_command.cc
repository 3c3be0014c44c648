// `spirl prior-rollout RUN_DIR`: judges a pretrained skill prior with no RL, by executing
// prior-sampled skills in a maze against random actions and random skills (see
// learner/pretrain/prior_rollout.h). Prints a table, a JSON line, and writes an SVG.

#include <cstdio>
#include <string>

#include "cli/command_registry.h"
#include "common/io/atomic_file.h"
#include "common/model/skill_model_io.h"
#include "envs/builtin_layouts.h"
#include "train/prior_rollout.h"

namespace spirl::cli {
namespace {

struct PriorRolloutFlags {
  std::string run_dir;
  std::string layout = "target40";
  std::string out;
  train::PriorRolloutOptions options;
};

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
  auto layout = envs::ResolveLayout(flags.layout);
  if (!layout.ok()) {
    std::fprintf(stderr, "spirl prior-rollout: %s\n", layout.status().ToString().c_str());
    return kExitUsage;
  }
  std::vector<envs::MazePanel> panels;
  auto stats = train::RunPriorRollouts(loaded->model.get(), *layout, envs::MazeEnvOptions{},
                                       flags.options, &panels);
  if (!stats.ok()) {
    std::fprintf(stderr, "spirl prior-rollout: %s\n", stats.status().ToString().c_str());
    return kExitFailure;
  }
  std::printf("%-15s %12s %12s %14s %10s %14s\n", "policy", "travel", "reach", "cells visited",
              "coverage", "wall hits/100");
  std::string json = "{\"layout\":\"" + flags.layout +
                     "\",\"episodes\":" + std::to_string(flags.options.episodes) +
                     ",\"steps\":" + std::to_string(flags.options.steps);
  for (const auto& s : *stats) {
    std::printf("%-15s %12.1f %12.2f %14.1f %10.4f %14.2f\n", train::RolloutPolicyName(s.policy),
                s.path_length, s.displacement, s.cells_visited, s.coverage, s.wall_hits_per_100);
    char buf[256];
    std::snprintf(
        buf, sizeof(buf),
        ",\"%s\":{\"travel\":%.2f,\"reach\":%.3f,\"cells_visited\":%.2f,\"coverage\":%.5f,"
        "\"wall_hits_per_100\":%.3f}",
        train::RolloutPolicyName(s.policy), s.path_length, s.displacement, s.cells_visited,
        s.coverage, s.wall_hits_per_100);
    json += buf;
  }
  json += "}";
  const std::string out = flags.out.empty() ? flags.run_dir + "/prior_rollouts.svg" : flags.out;
  envs::MazeSvgOptions svg;
  svg.columns = 3;
  svg.cell_pixels = layout->rows() > 25 ? 10 : 16;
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
      app->add_option("--layout", flags->layout,
                      "Maze: a built-in name, random:ROWSxCOLS:SEED, or a layout file")
          ->capture_default_str();
      app->add_option("--episodes", flags->options.episodes, "Episodes per policy")
          ->capture_default_str()
          ->check(CLI::Range(1, 100000));
      app->add_option("--steps", flags->options.steps, "Low-level steps per episode")
          ->capture_default_str()
          ->check(CLI::Range(1, 1000000));
      app->add_option("--seed", flags->options.seed, "Seed of starts and skill samples")
          ->capture_default_str();
      app->add_option("--out", flags->out, "SVG picture (default RUN_DIR/prior_rollouts.svg)");
      return [flags] { return RunPriorRollout(*flags); };
    });

}  // namespace spirl::cli
