#pragma once
// LoadDataset: reads a whole dataset file into memory, for trainers that sample random
// sub-trajectories from all episodes (datasets that fit in memory; otherwise stream with
// DatasetReader).

#include <string>
#include <vector>

#include "common/dataset/dataset_header.h"
#include "common/dataset/episode.h"
#include "common/status.h"

namespace spirl::dataset {

// A dataset file's header and every episode, in file order.
struct LoadedDataset {
  DatasetHeader header;
  std::vector<Episode> episodes;
  int64_t steps = 0;  // sum of episode lengths
};

// Reads every episode of `path`; fails with the reader's first error (DatasetReader), so a
// partly corrupt file is never silently loaded in part.
StatusOr<LoadedDataset> LoadDataset(const std::string& path);

}  // namespace spirl::dataset
