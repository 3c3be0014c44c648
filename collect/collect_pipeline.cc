#include "collect/collect_pipeline.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <optional>
#include <system_error>

#include "collect/collect_report.h"
#include "collect/maze_dataset_meta.h"
#include "collect/progress_line.h"

namespace spirl::collect {
namespace {

// The progress line on stderr, or none.
std::optional<ProgressLine> StderrProgress(bool enabled, int64_t total) {
  if (!enabled) return std::nullopt;
  return ProgressLine(stderr, isatty(STDERR_FILENO) != 0, total);
}

}  // namespace

Status CollectPipeline::Open(const dataset::DatasetHeader& header) {
  const std::filesystem::path parent = std::filesystem::path(out_).parent_path();
  std::error_code ignored;
  if (!parent.empty()) std::filesystem::create_directories(parent, ignored);
  SPIRL_ASSIGN_OR_RETURN(writer_, dataset::DatasetWriter::Create(out_, header));
  return OkStatus();
}

StatusOr<uint64_t> CollectPipeline::Close() {
  const uint64_t bytes = writer_->bytes_written();
  SPIRL_RETURN_IF_ERROR(writer_->Close());
  return bytes;
}

StatusOr<std::string> CollectPipeline::RunMaze(const MazeCollectOptions& options) {
  SPIRL_RETURN_IF_ERROR(Open(MazeDatasetHeader(options)));
  std::optional<ProgressLine> progress = StderrProgress(progress_, options.num_episodes);
  auto summary = CollectMazeEpisodes(
      options, [&](const dataset::Episode& episode) { return writer_->Append(episode); },
      [&](const MazeCollectSummary& s) {
        if (!progress) return;
        progress->Update(s.episodes, s.seconds, MazeProgressCounts(s, options.num_episodes));
      });
  if (progress) progress->Finish();
  SPIRL_RETURN_IF_ERROR(summary.status());
  SPIRL_ASSIGN_OR_RETURN(const uint64_t bytes, Close());
  return MazeSummaryJson(out_, *summary, options, bytes);
}

StatusOr<std::string> CollectPipeline::RunBlockStack(const BlockStackCollectOptions& options) {
  SPIRL_RETURN_IF_ERROR(Open(BlockStackDatasetHeader(options)));
  std::optional<ProgressLine> progress = StderrProgress(progress_, options.num_episodes);
  auto summary = CollectBlockStackEpisodes(
      options, [&](const dataset::Episode& episode) { return writer_->Append(episode); },
      [&](const BlockStackCollectSummary& s) {
        if (!progress) return;
        progress->Update(s.episodes, s.seconds, BlockStackProgressCounts(s));
      });
  if (progress) progress->Finish();
  SPIRL_RETURN_IF_ERROR(summary.status());
  SPIRL_ASSIGN_OR_RETURN(const uint64_t bytes, Close());
  return BlockStackSummaryJson(out_, *summary, options, bytes);
}

StatusOr<std::string> CollectPipeline::RunKitchen(const KitchenCollectOptions& options) {
  SPIRL_RETURN_IF_ERROR(Open(KitchenDatasetHeader(options)));
  std::optional<ProgressLine> progress = StderrProgress(progress_, options.num_episodes);
  auto summary = CollectKitchenEpisodes(
      options, [&](const dataset::Episode& episode) { return writer_->Append(episode); },
      [&](const KitchenCollectSummary& s) {
        if (!progress) return;
        progress->Update(s.episodes, s.seconds, KitchenProgressCounts(s));
      });
  if (progress) progress->Finish();
  SPIRL_RETURN_IF_ERROR(summary.status());
  SPIRL_ASSIGN_OR_RETURN(const uint64_t bytes, Close());
  return KitchenSummaryJson(out_, *summary, options, bytes);
}

}  // namespace spirl::collect
