#pragma once
// What a maze dataset file says about itself: the header `spirl collect` writes (domain
// "maze", the observation parts, a generator line with every collection setting) and the
// way back from an episode's layout_id (its layout's generator seed) to the layout.

#include <cstdint>

#include "collect/maze_collector.h"
#include "common/dataset/dataset_header.h"
#include "common/status.h"
#include "envs/maze_generator.h"

namespace spirl::collect {

// The dataset header for these options: domain "maze", the env's observation parts, and a
// generator line that MazeGeneratorFromHeader reads back.
dataset::DatasetHeader MazeDatasetHeader(const MazeCollectOptions& options);

// The maze generator options a header written by MazeDatasetHeader records;
// kInvalidArgument for another domain or a generator line without a maze size.
StatusOr<envs::MazeGeneratorOptions> MazeGeneratorFromHeader(const dataset::DatasetHeader& header);

// The layout of dataset layout id `layout_id` (the generator seed stored in every episode).
StatusOr<envs::MazeLayout> CollectedLayout(const envs::MazeGeneratorOptions& maze,
                                           uint64_t layout_id);

}  // namespace spirl::collect
