// `spirl collect`: makes the offline maze dataset with the scripted planner + PD controller
// on both cores, shows progress on stderr and prints a JSON summary as its last stdout line.

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "actor/collect/maze_collector.h"
#include "cli/command_registry.h"
#include "common/dataset/dataset_writer.h"

namespace spirl::cli {
namespace {

struct CollectFlags {
  std::string out = "data/maze.spirlds";
  actor::MazeCollectOptions options;
  bool progress = true;
};

// One progress line; on a terminal it rewrites itself, elsewhere it prints every 10%.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(int64_t total) : total_(total), tty_(isatty(STDERR_FILENO) != 0) {}
  void Update(const actor::MazeCollectSummary& s) {
    const int percent = static_cast<int>(100 * s.episodes / total_);
    if (!tty_ && percent / 10 == last_decile_) return;
    last_decile_ = percent / 10;
    std::fprintf(
        stderr,
        "%scollect: %3d%%  %lld/%lld episodes  %lld steps  %lld layouts  success %.3f  %.1fs%s",
        tty_ ? "\r" : "", percent, static_cast<long long>(s.episodes),
        static_cast<long long>(total_), static_cast<long long>(s.steps),
        static_cast<long long>(s.layouts), s.planner_success_rate(), s.seconds, tty_ ? "" : "\n");
  }
  void Finish() {
    if (tty_) std::fprintf(stderr, "\n");
  }

 private:
  int64_t total_;
  bool tty_;
  int last_decile_ = -1;
};

int RunCollect(const CollectFlags& flags) {
  const actor::MazeCollectOptions& options = flags.options;
  if (Status valid = actor::ValidateCollectOptions(options); !valid.ok()) {
    std::fprintf(stderr, "spirl collect: %s\n", valid.message().c_str());
    return kExitUsage;
  }
  const std::filesystem::path parent = std::filesystem::path(flags.out).parent_path();
  std::error_code ignored;
  if (!parent.empty()) std::filesystem::create_directories(parent, ignored);
  auto writer = dataset::DatasetWriter::Create(flags.out, actor::MazeDatasetHeader(options));
  if (!writer.ok()) {
    std::fprintf(stderr, "spirl collect: %s\n", writer.status().ToString().c_str());
    return kExitFailure;
  }
  ProgressPrinter printer(options.num_episodes);
  auto summary = actor::CollectMazeEpisodes(
      options, [&](const dataset::Episode& episode) { return (*writer)->Append(episode); },
      [&](const actor::MazeCollectSummary& s) {
        if (flags.progress) printer.Update(s);
      });
  if (flags.progress) printer.Finish();
  if (!summary.ok()) {
    std::fprintf(stderr, "spirl collect: %s\n", summary.status().ToString().c_str());
    return kExitFailure;
  }
  const uint64_t bytes = (*writer)->bytes_written();
  if (Status closed = (*writer)->Close(); !closed.ok()) {
    std::fprintf(stderr, "spirl collect: %s\n", closed.ToString().c_str());
    return kExitFailure;
  }
  const actor::MazeCollectSummary& s = *summary;
  std::printf(
      "{\"out\":\"%s\",\"episodes\":%lld,\"steps\":%lld,\"attempts\":%lld,\"reached_goal\":%lld,"
      "\"planner_success_rate\":%.4f,\"dropped_short\":%lld,\"layouts\":%lld,\"workers\":%d,"
      "\"bytes\":%llu,"
      "\"seconds\":%.2f}\n",
      flags.out.c_str(), static_cast<long long>(s.episodes), static_cast<long long>(s.steps),
      static_cast<long long>(s.attempts), static_cast<long long>(s.reached_goal),
      s.planner_success_rate(), static_cast<long long>(s.dropped_short),
      static_cast<long long>(s.layouts), options.num_workers,
      static_cast<unsigned long long>(bytes), s.seconds);
  return s.planner_success_rate() >= 0.0 ? kExitOk : kExitFailure;
}

std::function<int()> SetupCollect(CLI::App* app) {
  auto flags = std::make_shared<CollectFlags>();
  actor::MazeCollectOptions& o = flags->options;
  app->add_option("--out,-o", flags->out, "Dataset file to write")->capture_default_str();
  app->add_option("--episodes,-n", o.num_episodes, "Episodes to keep")->capture_default_str();
  app->add_option("--seed", o.seed, "Master seed (layouts and episodes derive from it)")
      ->capture_default_str();
  app->add_option("--workers,-j", o.num_workers, "Worker threads")->capture_default_str();
  app->add_option("--rows", o.maze.rows, "Rows of each random layout")->capture_default_str();
  app->add_option("--cols", o.maze.cols, "Columns of each random layout")->capture_default_str();
  app->add_option("--loop-probability", o.maze.loop_probability,
                  "Chance to open each inner wall (loops)")
      ->capture_default_str();
  app->add_option("--episodes-per-layout", o.episodes_per_layout, "Episodes run on each layout")
      ->capture_default_str();
  app->add_option("--max-steps", o.max_steps, "Steps after which an episode ends")
      ->capture_default_str();
  app->add_option("--min-steps", o.min_steps, "Episodes shorter than this are dropped")
      ->capture_default_str();
  app->add_option("--min-goal-distance", o.min_goal_distance,
                  "Least start-goal path length (cells)")
      ->capture_default_str();
  app->add_option("--max-goal-distance", o.max_goal_distance,
                  "Largest start-goal path length (cells)")
      ->capture_default_str();
  app->add_option("--goal-tolerance", o.goal_tolerance, "Goal reached within this distance")
      ->capture_default_str();
  app->add_option("--action-noise", o.controller.action_noise,
                  "Std of Gaussian noise on the PD action")
      ->capture_default_str();
  app->add_option("--waypoint-radius", o.controller.waypoint_radius,
                  "Distance at which a waypoint counts as reached")
      ->capture_default_str();
  app->add_option("--wall-rays", o.env.num_wall_rays, "Rays of the local wall view")
      ->capture_default_str();
  app->add_option("--wall-ray-range", o.env.wall_ray_range, "Range of the wall rays (cells)")
      ->capture_default_str();
  app->add_flag("!--no-progress", flags->progress, "Do not print progress on stderr");
  return [flags] { return RunCollect(*flags); };
}

}  // namespace

SPIRL_REGISTER_COMMAND(collect, "collect",
                       "Collect the offline maze dataset (planner + PD controller)", 10,
                       SetupCollect);

}  // namespace spirl::cli
