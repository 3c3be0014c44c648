#pragma once
// LocalCluster: `spirl run`. Starts replay, learner, evaluator and N actors of one service
// config as separate `spirl` processes on this machine, on ports the OS picks (loopback),
// supervises them (a crashed actor, evaluator, learner or replay is restarted on the same
// endpoints, the learner with --resume, up to launch.max_restarts times each), prints a
// progress line every few seconds, and when the learner has reached train.env_steps (or on
// a stop request) stops them in order: actors, evaluator (after its last evaluation), learner,
// replay. Run directory: service_config.pbtxt, logs/<role>.log, endpoints/, the daemons'
// files (metrics.csv from the evaluator, learner_metrics.csv, checkpoints), plus
// learning_curve.svg and summary.json written at the end.
// Data flow: processes -> run-dir files -> progress lines, summary.json, learning_curve.svg.
// Threading: Run() on one thread; `stop` may be set from a signal handler.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>

#include "common/status.h"

namespace spirl::process {

struct LocalClusterOptions {
  std::string config_path;   // the ServiceConfig file every daemon loads
  std::string spirl_binary;  // path of the `spirl` executable to start
  std::string run_dir;       // overrides train.run.run_dir when set
  uint32_t actors = 0;       // overrides launch.actors when > 0
  uint64_t env_steps = 0;    // overrides train.env_steps when > 0
  bool resume = false;       // continue a previous run in the same run_dir
  std::chrono::milliseconds progress_every{10000};
  std::FILE* progress = stdout;  // nullptr = quiet
};

// What summary.json holds.
struct ClusterSummary {
  std::string run_dir;
  int64_t env_steps = 0;  // learner's env steps after warm-up
  int64_t updates = 0;
  double initial_success_rate = 0;  // first deterministic evaluation (the untrained policy's)
  int64_t initial_updates = 0;      // the updates of the snapshot it evaluated
  double final_success_rate = 0;    // last deterministic evaluation
  double best_success_rate = 0;
  int evaluations = 0;
  double wall_s = 0;
  int restarts = 0;
  bool completed = false;      // reached env_steps (false: stopped early)
  std::string learning_curve;  // path of the picture
};

class LocalCluster {
 public:
  // Errors: InvalidArgument for a bad config; Unavailable when a daemon does not come up
  // (the message names it and its log file); Internal when a daemon keeps crashing.
  static StatusOr<ClusterSummary> Run(const LocalClusterOptions& options,
                                      const std::atomic<bool>* stop);
};

}  // namespace spirl::process
