// `spirl collect`: makes an offline dataset on both cores -- the maze's (scripted planner +
// PD controller), with --domain block_stack the block-stacking one (scripted
// pick-and-place), or with --domain kitchen the kitchen one (scripted subtasks) -- shows
// progress on stderr and prints a JSON summary as its last stdout line.

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cli/command_registry.h"
#include "collect/block_stack/block_stack_collect_config.h"
#include "collect/block_stack/block_stack_collector.h"
#include "collect/collect_config.h"
#include "collect/collect_pipeline.h"
#include "collect/kitchen/kitchen_collect_config.h"
#include "collect/kitchen/kitchen_collector.h"
#include "collect/maze_collector.h"
#include "common/config/text_config.h"

namespace spirl::cli {
namespace {

struct CollectFlags {
  std::string config;  // optional .pbtxt (proto::MazeCollectConfig or BlockStackCollectConfig)
  std::string domain = "maze";
  std::string out;
  collect::MazeCollectOptions flag_values;  // values of the flags; applied only where given
  std::vector<std::pair<CLI::Option*, std::function<void(collect::MazeCollectOptions&,
                                                         collect::MazeCollectOptions&)>>>
      overrides;
  CLI::Option* out_option = nullptr;
  bool progress = true;
  bool print_config = false;
};

// The pipeline's JSON summary as the last stdout line, or its error on stderr.
int PrintSummary(const StatusOr<std::string>& summary) {
  if (!summary.ok()) {
    std::fprintf(stderr, "spirl collect: %s\n", summary.status().ToString().c_str());
    return kExitFailure;
  }
  std::printf("%s\n", summary->c_str());
  return kExitOk;
}

// Config file (if any), then the flags given on the command line, then validation.
StatusOr<collect::MazeCollectOptions> ResolveOptions(CollectFlags& flags, std::string* out) {
  proto::MazeCollectConfig config;
  if (!flags.config.empty()) {
    SPIRL_ASSIGN_OR_RETURN(config, config::LoadTextConfig<proto::MazeCollectConfig>(flags.config));
  }
  SPIRL_ASSIGN_OR_RETURN(collect::MazeCollectOptions options,
                         collect::CollectOptionsFromConfig(config));
  for (auto& [option, apply] : flags.overrides) {
    if (option->count() > 0) apply(flags.flag_values, options);
  }
  *out = flags.out_option->count() > 0 ? flags.out : collect::CollectOutput(config);
  SPIRL_RETURN_IF_ERROR(collect::ValidateCollectOptions(options));
  return options;
}

int RunCollect(CollectFlags& flags) {
  std::string out;
  auto resolved = ResolveOptions(flags, &out);
  if (!resolved.ok()) {
    std::fprintf(stderr, "spirl collect: %s\n", resolved.status().ToString().c_str());
    return kExitUsage;
  }
  const collect::MazeCollectOptions& options = *resolved;
  if (flags.print_config) {
    std::printf("%s",
                config::PrintTextConfig(collect::CollectConfigFromOptions(options, out)).c_str());
    return kExitOk;
  }
  collect::CollectPipeline pipeline(out, flags.progress);
  return PrintSummary(pipeline.RunMaze(options));
}

// --domain block_stack: its config, then the flags that mean the same in both domains (the
// maze's other flags are refused), then the collection.
int RunBlockStackCollect(CollectFlags& flags) {
  auto usage = [](const std::string& message) {
    std::fprintf(stderr, "spirl collect --domain block_stack: %s\n", message.c_str());
    return kExitUsage;
  };
  proto::BlockStackCollectConfig config;
  if (!flags.config.empty()) {
    auto loaded = config::LoadTextConfig<proto::BlockStackCollectConfig>(flags.config);
    if (!loaded.ok()) return usage(loaded.status().ToString());
    config = *loaded;
  }
  auto resolved = collect::BlockStackCollectOptionsFromConfig(config);
  if (!resolved.ok()) return usage(resolved.status().ToString());
  collect::BlockStackCollectOptions options = *resolved;
  const collect::MazeCollectOptions& v = flags.flag_values;
  for (auto& [option, apply] : flags.overrides) {
    if (option->count() == 0) continue;
    if (option->check_lname("episodes")) {
      options.num_episodes = v.num_episodes;
    } else if (option->check_lname("seed")) {
      options.seed = v.seed;
    } else if (option->check_lname("workers")) {
      options.num_workers = v.num_workers;
    } else if (option->check_lname("max-steps")) {
      options.max_steps = v.max_steps;
    } else if (option->check_lname("action-noise")) {
      options.policy.action_noise = v.controller.action_noise;
    } else {
      return usage(option->get_name() +
                   " is a maze flag; block_stack takes --out, --episodes, --seed, --workers, "
                   "--max-steps, --action-noise and the rest from its config");
    }
  }
  if (Status valid = collect::ValidateBlockStackCollectOptions(options); !valid.ok())
    return usage(valid.ToString());
  const std::string out =
      flags.out_option->count() > 0 ? flags.out : collect::BlockStackCollectOutput(config);
  if (flags.print_config) {
    std::printf(
        "%s",
        config::PrintTextConfig(collect::BlockStackCollectConfigFromOptions(options, out)).c_str());
    return kExitOk;
  }
  collect::CollectPipeline pipeline(out, flags.progress);
  return PrintSummary(pipeline.RunBlockStack(options));
}

// --domain kitchen: its config, then the flags that mean the same in every domain (the
// maze's other flags are refused), then the collection; the summary reports each subtask's
// success rate under the action noise.
int RunKitchenCollect(CollectFlags& flags) {
  auto usage = [](const std::string& message) {
    std::fprintf(stderr, "spirl collect --domain kitchen: %s\n", message.c_str());
    return kExitUsage;
  };
  proto::KitchenCollectConfig config;
  if (!flags.config.empty()) {
    auto loaded = config::LoadTextConfig<proto::KitchenCollectConfig>(flags.config);
    if (!loaded.ok()) return usage(loaded.status().ToString());
    config = *loaded;
  }
  auto resolved = collect::KitchenCollectOptionsFromConfig(config);
  if (!resolved.ok()) return usage(resolved.status().ToString());
  collect::KitchenCollectOptions options = *resolved;
  const collect::MazeCollectOptions& v = flags.flag_values;
  for (auto& [option, apply] : flags.overrides) {
    if (option->count() == 0) continue;
    if (option->check_lname("episodes")) {
      options.num_episodes = v.num_episodes;
    } else if (option->check_lname("seed")) {
      options.seed = v.seed;
    } else if (option->check_lname("workers")) {
      options.num_workers = v.num_workers;
    } else if (option->check_lname("max-steps")) {
      options.max_steps = v.max_steps;
    } else if (option->check_lname("action-noise")) {
      options.policy.action_noise = v.controller.action_noise;
    } else {
      return usage(option->get_name() +
                   " is a maze flag; kitchen takes --out, --episodes, --seed, --workers, "
                   "--max-steps, --action-noise and the rest from its config");
    }
  }
  if (Status valid = collect::ValidateKitchenCollectOptions(options); !valid.ok())
    return usage(valid.ToString());
  const std::string out =
      flags.out_option->count() > 0 ? flags.out : collect::KitchenCollectOutput(config);
  if (flags.print_config) {
    std::printf(
        "%s",
        config::PrintTextConfig(collect::KitchenCollectConfigFromOptions(options, out)).c_str());
    return kExitOk;
  }
  collect::CollectPipeline pipeline(out, flags.progress);
  return PrintSummary(pipeline.RunKitchen(options));
}

std::function<int()> SetupCollect(CLI::App* app) {
  auto flags = std::make_shared<CollectFlags>();
  collect::MazeCollectOptions& v = flags->flag_values;
  // Declares a flag bound to `field(flag_values)`; given on the command line, it overrides
  // the config file's value.
  auto add = [&](const char* name, auto field, const char* help) {
    CLI::Option* option = app->add_option(name, field(v), help)->capture_default_str();
    flags->overrides.emplace_back(
        option, [field](collect::MazeCollectOptions& from, collect::MazeCollectOptions& to) {
          field(to) = field(from);
        });
  };
  using O = collect::MazeCollectOptions;
  app->add_option("config", flags->config,
                  "Optional config file (.pbtxt, spirl.proto.MazeCollectConfig; "
                  "spirl.proto.BlockStackCollectConfig with --domain block_stack, "
                  "spirl.proto.KitchenCollectConfig with --domain kitchen)");
  app->add_option("--domain", flags->domain,
                  "maze, block_stack (scripted pick-and-place) or kitchen (scripted subtasks); "
                  "block_stack and kitchen take --out, --episodes, --seed, --workers, "
                  "--max-steps, --action-noise, the rest from their config")
      ->check(CLI::IsMember({"maze", "block_stack", "kitchen"}))
      ->capture_default_str();
  flags->out = "data/maze.spirlds";
  flags->out_option =
      app->add_option("--out,-o", flags->out,
                      "Dataset file to write (block_stack: default data/block_stack.spirlds, "
                      "kitchen: data/kitchen.spirlds)")
          ->capture_default_str();
  add(
      "--episodes,-n", [](O & o) -> auto& { return o.num_episodes; }, "Episodes to keep");
  add(
      "--seed", [](O & o) -> auto& { return o.seed; },
      "Master seed (layouts and episodes derive from it)");
  add(
      "--workers,-j", [](O & o) -> auto& { return o.num_workers; }, "Worker threads");
  add(
      "--rows", [](O & o) -> auto& { return o.maze.rows; }, "Rows of each random layout");
  add(
      "--cols", [](O & o) -> auto& { return o.maze.cols; }, "Columns of each random layout");
  static const std::map<std::string, envs::MazeStyle> kStyles = {
      {"corridors", envs::MazeStyle::kCorridors},
      {"rooms", envs::MazeStyle::kRooms},
      {"mixed", envs::MazeStyle::kMixed}};
  CLI::Option* style =
      app->add_option("--style", v.maze.style,
                      "Layout family: corridors, rooms (D4RL style) or mixed (each layout picks "
                      "one; the default)")
          ->transform(CLI::CheckedTransformer(kStyles));
  flags->overrides.emplace_back(style, [](O& from, O& to) { to.maze.style = from.maze.style; });
  add(
      "--loop-probability", [](O & o) -> auto& { return o.maze.loop_probability; },
      "Chance to open each inner wall of corridor layouts (loops)");
  add(
      "--episodes-per-layout", [](O & o) -> auto& { return o.episodes_per_layout; },
      "Episodes run on each layout");
  add(
      "--max-steps", [](O & o) -> auto& { return o.max_steps; },
      "Steps after which an episode ends");
  add(
      "--min-steps", [](O & o) -> auto& { return o.min_steps; },
      "Episodes shorter than this are dropped");
  add(
      "--min-goal-distance", [](O & o) -> auto& { return o.min_goal_distance; },
      "Least start-goal path length (cells)");
  add(
      "--max-goal-distance", [](O & o) -> auto& { return o.max_goal_distance; },
      "Largest start-goal path length (cells)");
  add(
      "--goal-tolerance", [](O & o) -> auto& { return o.goal_tolerance; },
      "Goal reached within this distance");
  add(
      "--action-noise", [](O & o) -> auto& { return o.controller.action_noise; },
      "Std of Gaussian noise on the PD action");
  add(
      "--waypoint-radius", [](O & o) -> auto& { return o.controller.waypoint_radius; },
      "Distance at which a waypoint counts as reached");
  add(
      "--wall-rays", [](O & o) -> auto& { return o.env.num_wall_rays; },
      "Rays of the local wall view");
  add(
      "--wall-ray-range", [](O & o) -> auto& { return o.env.wall_ray_range; },
      "Range of the wall rays (cells)");
  app->add_flag("!--no-progress", flags->progress, "Do not print progress on stderr");
  app->add_flag("--print-config", flags->print_config,
                "Print the resolved config (.pbtxt) and exit");
  return [flags] {
    if (flags->domain == "block_stack") return RunBlockStackCollect(*flags);
    if (flags->domain == "kitchen") return RunKitchenCollect(*flags);
    return RunCollect(*flags);
  };
}

}  // namespace

SPIRL_REGISTER_COMMAND(collect, "collect",
                       "Collect an offline dataset: maze (planner + PD controller), block_stack "
                       "(scripted pick-and-place) or kitchen (scripted subtasks)",
                       10, SetupCollect);

}  // namespace spirl::cli
