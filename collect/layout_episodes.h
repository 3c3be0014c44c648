#pragma once
// One unit of collection work: generate the k-th random layout and run the scripted
// controller for each of its episodes. Pure function of (options, k): the collector's
// determinism rests on it.

#include <cstdint>
#include <vector>

#include "collect/maze_collector.h"
#include "common/dataset/episode.h"

namespace spirl::collect {

// The episodes of one layout and what happened to the attempts.
struct LayoutEpisodes {
  int64_t layout_index = 0;
  uint64_t layout_id = 0;  // generator seed of the layout
  std::vector<dataset::Episode> kept;
  int64_t attempts = 0;
  int64_t reached_goal = 0;
  int64_t dropped_short = 0;
};

// The generator seed of layout k for a collection with master seed `seed`.
uint64_t CollectLayoutId(uint64_t seed, int64_t layout_index);

// Runs options.episodes_per_layout attempts on layout `layout_index`. Fails only when the
// options cannot make a layout (validated options never do).
StatusOr<LayoutEpisodes> RunLayoutEpisodes(const MazeCollectOptions& options, int64_t layout_index);

}  // namespace spirl::collect
