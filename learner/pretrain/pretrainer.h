#pragma once
// Pretrainer: phase 1 of SPiRL. Trains the SkillModel on H-step windows of an offline
// dataset with RAdam, validates on held-out episodes, logs progress and a metrics CSV, and
// writes checkpoints atomically. Batch k and its posterior noise depend only on (seed, k),
// so a resumed run reproduces an uninterrupted one exactly, with or without prefetching.
// run.threads: 2 runs the prior's part of each step beside the encoder's and decoder's
// (SkillModel::LossAndBackward), with the same results bit for bit.
//
// Run directory: config.pbtxt (resolved config), metrics.csv, checkpoint.spirlts (model +
// optimiser + step), and skill_model.{spirlts,pbtxt} (the trained model for downstream RL).

#include <atomic>
#include <memory>
#include <string>

#include "common/metrics/metrics_csv.h"
#include "common/model/skill_model.h"
#include "common/optim/radam.h"
#include "learner/pretrain/skill_window_dataset.h"
#include "proto/skill_model.pb.h"

namespace spirl::learner {

// Loss averages over a set of batches.
struct SkillLossMeans {
  double reconstruction = 0, kl = 0, prior_nll = 0, total = 0;
  double baseline_reconstruction = 0;  // predicting the mean training action
};

// Owns the model, optimiser, data and run directory of one pretraining run.
class Pretrainer {
 public:
  // Loads the dataset, validates the config against it, prepares the run directory. With
  // `resume`, restores checkpoint.spirlts and checks the stored config matches.
  static StatusOr<std::unique_ptr<Pretrainer>> Create(proto::PretrainConfig config, bool resume);

  // Trains until config.steps (or until `stop` becomes true: then checkpoints and returns
  // Cancelled). Returns the final validation losses.
  StatusOr<SkillLossMeans> Run(const std::atomic<bool>* stop = nullptr);

  // One optimisation step on batch `step` (exposed for benchmarks and tests).
  SkillLossMeans TrainStep(int64_t step, const model::SkillBatch& batch);
  // Losses on the fixed validation batches (BatchNorm in eval mode, fixed noise).
  SkillLossMeans Validate();
  model::SkillBatch MakeBatch(int64_t step) const;

  int64_t step() const { return step_; }
  const proto::PretrainConfig& config() const { return config_; }
  model::SkillModel& model() { return *model_; }
  const SkillWindowDataset& data() const { return data_; }
  Status SaveCheckpoint();

 private:
  Pretrainer(proto::PretrainConfig config, SkillWindowDataset data);
  Status LoadCheckpoint();
  std::string RunPath(const std::string& file) const {
    return config_.run().run_dir() + "/" + file;
  }
  proto::SkillModelSpec Spec() const;

  proto::PretrainConfig config_;
  SkillWindowDataset data_;
  std::unique_ptr<model::SkillModel> model_;
  std::unique_ptr<optim::RAdam> optimizer_;
  std::unique_ptr<SideThread> side_thread_;  // run.threads == 2: the prior's part of each step
  nn::Rng root_rng_;
  int64_t step_ = 0;
};

}  // namespace spirl::learner
