#pragma once
// What a collection reports, per domain: the counts part of its progress line
// (progress_line.h), and the JSON summary line `spirl collect` prints last on stdout (the
// output path, the collector's counts, the settings that shaped them and the file's size; one
// object on one line, no trailing newline).

#include <cstdint>
#include <string>

#include "collect/block_stack/block_stack_collector.h"
#include "collect/kitchen/kitchen_collector.h"
#include "collect/maze_collector.h"

namespace spirl::collect {

// "<episodes>/<total> episodes  <steps> steps  <layouts> layouts  success <rate>".
std::string MazeProgressCounts(const MazeCollectSummary& summary, int64_t total_episodes);
// "<episodes> episodes  <steps> steps  towers <tower success rate>".
std::string BlockStackProgressCounts(const BlockStackCollectSummary& summary);
// "<episodes> episodes  <steps> steps  subtasks <overall subtask success rate>".
std::string KitchenProgressCounts(const KitchenCollectSummary& summary);

// The maze run's summary: episodes, steps, attempts, planner success, layouts, workers.
std::string MazeSummaryJson(const std::string& out, const MazeCollectSummary& summary,
                            const MazeCollectOptions& options, uint64_t bytes);

// The block-stacking run's summary (domain "block_stack"): towers and their success rate.
std::string BlockStackSummaryJson(const std::string& out, const BlockStackCollectSummary& summary,
                                  const BlockStackCollectOptions& options, uint64_t bytes);

// The kitchen run's summary (domain "kitchen"): plans, and each subtask's success rate.
std::string KitchenSummaryJson(const std::string& out, const KitchenCollectSummary& summary,
                               const KitchenCollectOptions& options, uint64_t bytes);

}  // namespace spirl::collect
