#pragma once
// One `spirl collect` run into a dataset file:
// open the file (parent directory made) -> collector -> sink appends each episode, progress
// line on stderr -> close (renames "<out>.partial" to <out>) -> the JSON summary line.
// The command line only resolves the options and the output path, then calls Run*.

#include <memory>
#include <string>

#include "collect/block_stack/block_stack_collector.h"
#include "collect/kitchen/kitchen_collector.h"
#include "collect/maze_collector.h"
#include "common/dataset/dataset_writer.h"
#include "common/status.h"

namespace spirl::collect {

// Runs one collection into the dataset file `out`; one Run* call per object.
class CollectPipeline {
 public:
  // Writes to `out`; with `progress`, a progress line on stderr (rewritten on a terminal).
  CollectPipeline(std::string out, bool progress) : out_(std::move(out)), progress_(progress) {}

  // Each runs the domain's collector into the file and returns its JSON summary line (no
  // newline). Errors: the file cannot be created, the collector or its sink failed, or the
  // close failed. After a collector failure the unfinished file stays open until this
  // object is destroyed, which leaves "<out>.partial" (and logs a warning saying so).
  StatusOr<std::string> RunMaze(const MazeCollectOptions& options);
  StatusOr<std::string> RunBlockStack(const BlockStackCollectOptions& options);
  StatusOr<std::string> RunKitchen(const KitchenCollectOptions& options);

 private:
  // Opens out_ with `header` (making its parent directory).
  Status Open(const dataset::DatasetHeader& header);
  // Closes the file after a successful collection; returns the bytes written.
  StatusOr<uint64_t> Close();

  std::string out_;
  bool progress_;
  std::unique_ptr<dataset::DatasetWriter> writer_;  // open between Open and Close
};

}  // namespace spirl::collect
