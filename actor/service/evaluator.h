#pragma once
// Evaluator: `spirl actor CONFIG --eval` — follows the learner's snapshots and, whenever
// one arrives with updates >= (last evaluated updates + actor.eval_every_updates) (the
// first snapshot is always evaluated), plays actor.eval_episodes deterministic and as many
// stochastic episodes on its own environment (train.env), exactly like SacTrainer::Evaluate:
// one envs::EpisodeRunner (one SkillExecutor), episode e of round r seeded
// envs::EvaluationSeed(r, e, mode). It inserts nothing.
//   ParameterClient -> PolicyNet -> eval episodes -> <run_dir>/metrics.csv (one row per
//   evaluation: env_steps, updates, success_rate, return, success_rate_stochastic,
//   return_stochastic, policy_version, wall_s, then for a domain with an episode score
//   (block stacking) <score> and <score>_stochastic, e.g. stacked_blocks) and
//   <run_dir>/eval_summary.json (latest and best, rewritten atomically after every row).
// env_steps and updates are the snapshot's; wall_s counts from the evaluator's start. An
// existing metrics.csv with the same columns is appended to.
// Threading: Run blocks the calling thread; `stop` may be set from anywhere.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "actor/service/parameter_client.h"
#include "common/metrics/metrics_csv.h"
#include "common/model/actor_models.h"
#include "common/model/skill_executor.h"
#include "envs/env.h"
#include "envs/episode_runner.h"
#include "proto/service.pb.h"

namespace spirl::actor {

struct EvaluatorOptions {
  proto::ServiceConfig config;   // validated; train.run.run_dir receives the files
  uint64_t max_evaluations = 0;  // stop after this many rows (0 = until stopped)
  zmq::context_t* context = nullptr;
};

// One metrics row.
struct EvalRow {
  uint64_t env_steps = 0, updates = 0, policy_version = 0;
  envs::EpisodeSummary deterministic, stochastic;  // over eval_episodes episodes each
  double wall_s = 0;
};

class Evaluator {
 public:
  static constexpr char kMetricsFile[] = "metrics.csv";
  static constexpr char kSummaryFile[] = "eval_summary.json";

  // Loads models, creates the environment, the run directory and the sockets. Errors: bad
  // model files, an existing metrics.csv with other columns, an unwritable run directory.
  static StatusOr<std::unique_ptr<Evaluator>> Create(EvaluatorOptions options);

  // Serves snapshots until `stop` or max_evaluations. Errors: I/O failures writing the files.
  Status Run(const std::atomic<bool>& stop);

  // The episodes of evaluation round `round` with the current parameters.
  envs::EpisodeSummary Evaluate(bool deterministic, uint64_t round);
  // Loads a snapshot and, if it is due, evaluates it and writes the row; returns it.
  StatusOr<std::optional<EvalRow>> Consider(const proto::ParameterSnapshot& snapshot);

  uint64_t evaluations() const { return round_; }

 private:
  explicit Evaluator(EvaluatorOptions options) : options_(std::move(options)) {}
  Status WriteSummary(const EvalRow& row);
  std::string RunPath(const char* file) const {
    return options_.config.train().run().run_dir() + "/" + file;
  }

  EvaluatorOptions options_;
  model::ActorModels models_;
  std::unique_ptr<envs::Env> env_;
  std::string score_name_;  // the domain's score column ("" = none)
  std::unique_ptr<model::SkillExecutor> executor_;
  std::optional<envs::EpisodeRunner> runner_;  // on env_ with executor_
  std::unique_ptr<ParameterClient> params_;
  std::optional<metrics::MetricsCsv> csv_;
  std::chrono::steady_clock::time_point start_;
  std::optional<uint64_t> last_evaluated_updates_;
  uint64_t round_ = 0;
  std::optional<EvalRow> best_;
};

}  // namespace spirl::actor
