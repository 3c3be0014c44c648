#include "collect/maze_collector.h"

#include <chrono>
#include <condition_variable>
#include <map>
#include <thread>

#include "collect/layout_episodes.h"
#include "common/sync/mutex.h"

namespace spirl::collect {
namespace {

// Layouts a worker may run ahead of the sink (bounds the reorder buffer's memory).
constexpr int64_t kLookaheadPerWorker = 3;

// Shared state of one collection: workers claim layout indices and deposit results; the
// caller's thread drains them in index order.
struct CollectState {
  Mutex mutex;
  std::condition_variable changed;
  int64_t next_claim SPIRL_GUARDED_BY(mutex) = 0;  // next layout index to hand to a worker
  int64_t next_drain SPIRL_GUARDED_BY(mutex) = 0;  // next layout index the sink needs
  int64_t window = 0;  // claims may not pass next_drain + window (set before the workers start)
  bool stop SPIRL_GUARDED_BY(mutex) = false;
  std::map<int64_t, StatusOr<LayoutEpisodes>> done SPIRL_GUARDED_BY(mutex);
};

void WorkerLoop(const MazeCollectOptions& options, CollectState& state) {
  while (true) {
    int64_t index;
    {
      MutexLock lock(&state.mutex);
      while (!(state.stop || state.next_claim < state.next_drain + state.window))
        lock.Wait(&state.changed);
      if (state.stop) return;
      index = state.next_claim++;
    }
    StatusOr<LayoutEpisodes> result = RunLayoutEpisodes(options, index);
    {
      MutexLock lock(&state.mutex);
      state.done.emplace(index, std::move(result));
    }
    state.changed.notify_all();
  }
}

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
  CollectState state;
  state.window = kLookaheadPerWorker * options.num_workers;
  std::vector<std::thread> workers;
  for (int w = 0; w < options.num_workers; ++w)
    workers.emplace_back(WorkerLoop, std::cref(options), std::ref(state));
  auto stop_workers = [&] {
    {
      MutexLock lock(&state.mutex);
      state.stop = true;
    }
    state.changed.notify_all();
    for (std::thread& worker : workers) worker.join();
  };

  MazeCollectSummary summary;
  Status status;
  while (summary.episodes < options.num_episodes && status.ok()) {
    StatusOr<LayoutEpisodes> result = InternalError("unset");
    {
      MutexLock lock(&state.mutex);
      while (!(state.done.count(state.next_drain) > 0)) lock.Wait(&state.changed);
      auto it = state.done.find(state.next_drain);
      result = std::move(it->second);
      state.done.erase(it);
      ++state.next_drain;
    }
    state.changed.notify_all();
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
  stop_workers();
  if (!status.ok()) return status;
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return summary;
}

}  // namespace spirl::collect
