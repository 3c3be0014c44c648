#pragma once
// Dataset statistics (episode counts and lengths, success rate, per-dimension observation and
// action summaries), computed in one streaming pass so files larger than memory work.

#include <cstdint>
#include <string>
#include <vector>

#include "common/dataset/dataset_header.h"
#include "common/dataset/episode.h"
#include "common/dataset/running_stats.h"
#include "common/status.h"

namespace spirl::dataset {

// What ScanDataset reports. Means and standard deviations are over all steps of all episodes;
// with no episodes every number is zero.
struct DatasetStats {
  DatasetHeader header;
  int64_t episodes = 0;
  int64_t steps = 0;
  int min_length = 0;
  double mean_length = 0.0;
  int max_length = 0;
  double success_fraction = 0.0;
  std::vector<SummaryStats> observation;  // header.obs_dim entries
  std::vector<SummaryStats> action;       // header.action_dim entries
  SummaryStats reward;                    // per-step reward
  SummaryStats episode_return;            // sum of rewards per episode
};

// Adds episodes one by one; use it to get statistics while writing or reading a dataset.
class DatasetStatsAccumulator {
 public:
  explicit DatasetStatsAccumulator(DatasetHeader header);
  // `episode` must match the header's dimensions (ValidateEpisode).
  void Add(const Episode& episode);
  DatasetStats Finish() const;

 private:
  DatasetHeader header_;
  int64_t episodes_ = 0;
  int64_t steps_ = 0;
  int64_t successes_ = 0;
  int min_length_ = 0;
  int max_length_ = 0;
  std::vector<RunningStats> observation_;
  std::vector<RunningStats> action_;
  RunningStats reward_;
  RunningStats return_;
};

// Reads the whole file once with DatasetReader and returns its statistics, or the reader's
// first error (the path and byte offset of a bad record).
StatusOr<DatasetStats> ScanDataset(const std::string& path);

}  // namespace spirl::dataset
