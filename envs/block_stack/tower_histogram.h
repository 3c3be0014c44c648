#pragma once
// Tower heights in a block-stacking dataset: for every episode, the highest standing tower
// (TowerState::stacked_blocks: block sizes above its base, whatever was grasped) in its first
// and in its last observation, counted per height. What `spirl dataset info` reports for
// block_stack files: how tall the data's towers start and end (the reference's data ends
// 3-5 tall).
// Threading: plain functions.

#include <cstdint>
#include <map>
#include <string>

#include "common/status.h"

namespace spirl::envs {

struct TowerHistogram {
  std::map<int, int64_t> start;  // stacked blocks in the first observation -> episodes
  std::map<int, int64_t> end;    // ... in the last observation
};

// Reads `path` once. Errors: those of DatasetReader, and kInvalidArgument when the file is
// not a block_stack dataset or has no "blocks" observation part.
StatusOr<TowerHistogram> ScanTowerHeights(const std::string& path);

// " start {0: 12, 1: 30}  end {2: 40}" / JSON {"start":{"0":12,...},"end":{...}}.
std::string FormatTowerHistogramText(const TowerHistogram& h);
std::string FormatTowerHistogramJson(const TowerHistogram& h);

}  // namespace spirl::envs
