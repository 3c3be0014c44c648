#include "collect/maze_collector.h"

#include <chrono>
#include <memory>

#include "collect/layout_episodes.h"
#include "collect/ordered_work_pool.h"

namespace spirl::collect {
namespace {

// Layouts a worker may run ahead of the sink (bounds the reorder buffer's memory).
constexpr int64_t kLookaheadPerWorker = 3;

}  // namespace

Status ValidateCollectOptions(const MazeCollectOptions& o) {
  if (o.num_episodes <= 0) return InvalidArgumentError("collect: episodes must be positive");
  if (o.maze.rows < 3 || o.maze.cols < 3)
    return InvalidArgumentError("collect: maze size must be at least 3 x 3");
  if (o.episodes_per_layout <= 0)
    return InvalidArgumentError("collect: episodes_per_layout must be positive");
  if (o.max_steps <= 0) return InvalidArgumentError("collect: max_steps must be positive");
  if (o.min_steps > o.max_steps)
    return InvalidArgumentError("collect: min_steps must not exceed max_steps");
  if (o.min_goal_distance < 1 || o.max_goal_distance < o.min_goal_distance) {
    return InvalidArgumentError("collect: need 1 <= min_goal_distance <= max_goal_distance");
  }
  if (!(o.goal_tolerance > 0.0))
    return InvalidArgumentError("collect: goal_tolerance must be positive");
  if (!(o.controller.action_noise >= 0.0))
    return InvalidArgumentError("collect: action_noise must be >= 0");
  if (o.num_workers < 1 || o.num_workers > 256)
    return InvalidArgumentError("collect: workers must be in [1, 256]");
  return OkStatus();
}

StatusOr<MazeCollectSummary> CollectMazeEpisodes(const MazeCollectOptions& options,
                                                 const EpisodeSink& sink,
                                                 const CollectProgress& progress) {
  SPIRL_RETURN_IF_ERROR(ValidateCollectOptions(options));
  const auto started = std::chrono::steady_clock::now();
  // Layout k's episodes, computed on the workers, reach the sink in layout order.
  auto pool = std::make_unique<OrderedWorkPool<StatusOr<LayoutEpisodes>>>(
      options.num_workers, kLookaheadPerWorker * options.num_workers, [&options] {
        return [&options](int64_t index) { return RunLayoutEpisodes(options, index); };
      });
  MazeCollectSummary summary;
  Status status;
  while (summary.episodes < options.num_episodes && status.ok()) {
    StatusOr<LayoutEpisodes> result = pool->Next();
    if (!result.ok()) {
      status = result.status();
      break;
    }
    LayoutEpisodes& batch = *result;
    ++summary.layouts;
    for (const dataset::Episode& episode : batch.kept) {
      if (summary.episodes >= options.num_episodes) break;
      status = sink(episode);
      if (!status.ok()) break;
      ++summary.episodes;
      summary.steps += episode.length();
    }
    summary.attempts += batch.attempts;
    summary.reached_goal += batch.reached_goal;
    summary.dropped_short += batch.dropped_short;
    summary.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (progress && status.ok()) progress(summary);
  }
  pool.reset();  // stops and joins the workers
  if (!status.ok()) return status;
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return summary;
}

}  // namespace spirl::collect
