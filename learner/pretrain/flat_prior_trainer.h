#pragma once
// FlatPriorTrainer: `spirl pretrain` in flat mode. Learns a flat action prior p(a | s) from
// the offline dataset by maximum likelihood (this is also behaviour cloning): the network is
// the skill prior's architecture with an action-sized head, modelling u = atanh(a) as a
// diagonal Gaussian, so that a = tanh(u) matches the flat SAC policy's squashing.
// Run directory: config.pbtxt, metrics.csv, flat_prior.{spirlts,pbtxt}.

#include <atomic>
#include <memory>
#include <string>

#include "common/model/flat_prior_io.h"
#include "common/model/skill_prior_net.h"
#include "common/optim/radam.h"
#include "learner/pretrain/skill_window_dataset.h"
#include "proto/skill_model.pb.h"

namespace spirl::learner {

// u = atanh(a) with |a| clipped below 1 (the dataset's actions may sit on the bounds).
nn::Matrix AtanhActions(const nn::Matrix& actions);

// Trains p(u | s) on single dataset steps.
class FlatPriorTrainer {
 public:
  static StatusOr<std::unique_ptr<FlatPriorTrainer>> Create(proto::PretrainConfig config);
  // Returns the final validation NLL (nats per step, summed over action dims).
  StatusOr<double> Run(const std::atomic<bool>* stop = nullptr);
  double ValidationNll();
  model::SkillPriorNet& net() { return *net_; }

 private:
  FlatPriorTrainer(proto::PretrainConfig config, SkillWindowDataset data);
  std::string RunPath(const std::string& f) const { return config_.run().run_dir() + "/" + f; }
  Status Save();

  proto::PretrainConfig config_;
  SkillWindowDataset data_;
  nn::Rng root_;
  std::unique_ptr<model::SkillPriorNet> net_;
  std::unique_ptr<optim::RAdam> optimizer_;
  int64_t step_ = 0;
};

}  // namespace spirl::learner
