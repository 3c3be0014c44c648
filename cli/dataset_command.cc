// `spirl dataset info FILE [--json]`: prints a dataset file's header and statistics (one
// streaming pass; see common/dataset/dataset_stats.h), and for block stacking the towers'
// heights at each episode's start and end (envs/block_stack/tower_histogram.h). Errors go to
// stderr, exit kExitFailure.

#include <cstdio>
#include <memory>
#include <string>

#include "cli/command_registry.h"
#include "common/dataset/dataset_stats.h"
#include "common/dataset/dataset_stats_format.h"
#include "envs/block_stack/tower_histogram.h"

namespace spirl::cli {
namespace {

struct InfoOptions {
  std::string path;
  bool json = false;
};

int RunInfo(const InfoOptions& options) {
  StatusOr<dataset::DatasetStats> stats = dataset::ScanDataset(options.path);
  if (!stats.ok()) {
    std::fprintf(stderr, "spirl dataset info: %s\n", stats.status().ToString().c_str());
    return kExitFailure;
  }
  std::string text = options.json ? dataset::FormatDatasetStatsJson(*stats, options.path)
                                  : dataset::FormatDatasetStatsText(*stats, options.path);
  if (stats->header.domain == "block_stack") {
    // How tall the towers stand in each episode's first and last observation.
    StatusOr<envs::TowerHistogram> towers = envs::ScanTowerHeights(options.path);
    if (!towers.ok()) {
      std::fprintf(stderr, "spirl dataset info: %s\n", towers.status().ToString().c_str());
      return kExitFailure;
    }
    if (options.json && !text.empty() && text.back() == '}') {
      text.pop_back();
      text += ",\"tower_heights\":" + envs::FormatTowerHistogramJson(*towers) + "}";
    } else if (!options.json) {
      text +=
          "tower heights (stacked blocks, episodes): " + envs::FormatTowerHistogramText(*towers) +
          "\n";
    }
  }
  std::fputs(text.c_str(), stdout);
  if (options.json) std::fputc('\n', stdout);
  return std::fflush(stdout) == 0 ? kExitOk : kExitFailure;
}

std::function<int()> SetupDatasetCommand(CLI::App* app) {
  app->require_subcommand(1);
  auto options = std::make_shared<InfoOptions>();
  CLI::App* info = app->add_subcommand("info", "Print a dataset file's header and statistics");
  info->add_option("file", options->path, "Dataset file written by `spirl collect`")->required();
  info->add_flag("--json", options->json, "Print one JSON line instead of text");
  return [options, info] {
    if (info->parsed()) return RunInfo(*options);
    return kExitUsage;
  };
}

}  // namespace

SPIRL_REGISTER_COMMAND(dataset, "dataset", "Inspect offline dataset files (`dataset info FILE`)",
                       15, SetupDatasetCommand);

}  // namespace spirl::cli
