#include "learner/pretrain/flat_prior_trainer.h"

#include <spdlog/spdlog.h>

#include <filesystem>

#include "common/config/text_config.h"
#include "common/io/tensor_io.h"
#include "common/metrics/metrics_csv.h"
#include "common/nn/parameter_io.h"
#include "common/optim/clip_grad_norm.h"
#include "learner/pretrain/pretrain_config.h"

namespace spirl::learner {
namespace {

proto::SkillModelConfig FlatNetConfig(proto::SkillModelConfig c, int action_dim) {
  c.set_latent_dim(static_cast<uint32_t>(action_dim));
  c.set_horizon(1);
  c.set_prior(proto::SkillModelConfig::GAUSSIAN);
  return c;
}

}  // namespace

nn::Matrix AtanhActions(const nn::Matrix& actions) {
  constexpr float kLimit = 0.999f;
  return actions.cwiseMax(-kLimit).cwiseMin(kLimit).array().atanh().matrix();
}

FlatPriorTrainer::FlatPriorTrainer(proto::PretrainConfig config, SkillWindowDataset data)
    : config_(std::move(config)), data_(std::move(data)), root_(config_.run().seed()) {
  nn::Rng init = root_.Fork("init");
  net_ = std::make_unique<model::SkillPriorNet>(
      "prior", FlatNetConfig(config_.model(), data_.action_dim()), data_.prior_dim(), &init);
  optimizer_ = std::make_unique<optim::RAdam>(net_->Parameters(),
                                              optim::RAdamOptions{.lr = config_.learning_rate()});
}

StatusOr<std::unique_ptr<FlatPriorTrainer>> FlatPriorTrainer::Create(proto::PretrainConfig config) {
  // The dataset's domain picks the default prior inputs.
  SPIRL_RETURN_IF_ERROR(ResolvePretrainConfig(&config).status());
  const auto& m = config.model();
  WindowDatasetOptions options{
      .horizon = 1,
      .prior_parts = {m.prior_obs_parts().begin(), m.prior_obs_parts().end()},
      .validation_fraction = config.validation_fraction(),
      .split_seed = config.run().seed()};
  SPIRL_ASSIGN_OR_RETURN(SkillWindowDataset data,
                         SkillWindowDataset::Load(config.dataset(), options));
  std::error_code ec;
  std::filesystem::create_directories(config.run().run_dir(), ec);
  if (ec)
    return InternalError("cannot create run directory " + config.run().run_dir() + ": " +
                         ec.message());
  SPIRL_RETURN_IF_ERROR(config::SaveTextConfig(config.run().run_dir() + "/config.pbtxt", config));
  return std::unique_ptr<FlatPriorTrainer>(
      new FlatPriorTrainer(std::move(config), std::move(data)));
}

double FlatPriorTrainer::ValidationNll() {
  double nll = 0;
  const int n = static_cast<int>(config_.validation_batches());
  const Split split =
      data_.num_windows(Split::kValidation) > 0 ? Split::kValidation : Split::kTrain;
  for (int i = 0; i < n; ++i) {
    nn::Rng rng = root_.Fork("validation").Fork(static_cast<uint64_t>(i));
    model::SkillBatch b = data_.Sample(split, static_cast<int>(config_.batch_size()), &rng);
    nn::Tape tape;
    auto p = net_->Forward(tape, tape.Constant(b.prior_input), /*training=*/false);
    nll -= p.LogProb(tape.Constant(AtanhActions(b.actions[0]))).value().mean() / n;
  }
  return nll;
}

Status FlatPriorTrainer::Save() {
  proto::TensorSet set;
  SPIRL_RETURN_IF_ERROR(io::PackTensors(nn::ValuesAsNamedTensors(net_->State()), &set));
  set.set_model("flat_prior");
  set.set_version(static_cast<uint64_t>(step_));
  SPIRL_RETURN_IF_ERROR(io::SaveTensorSet(RunPath(model::kFlatPriorWeightsFile), set));
  proto::SkillModelSpec spec;
  *spec.mutable_model() = FlatNetConfig(config_.model(), data_.action_dim());
  spec.set_domain(data_.domain());
  spec.set_action_dim(static_cast<uint32_t>(data_.action_dim()));
  spec.set_prior_input_dim(static_cast<uint32_t>(data_.prior_dim()));
  spec.set_dataset(config_.dataset());
  spec.set_steps(static_cast<uint64_t>(step_));
  return config::SaveTextConfig(RunPath(model::kFlatPriorSpecFile), spec);
}

StatusOr<double> FlatPriorTrainer::Run(const std::atomic<bool>* stop) {
  SPIRL_ASSIGN_OR_RETURN(
      metrics::MetricsCsv csv,
      metrics::MetricsCsv::Create(RunPath("metrics.csv"), {"step", "train_nll", "val_nll"}));
  const int64_t total = static_cast<int64_t>(config_.steps());
  double window = 0;
  int window_steps = 0;
  double val = ValidationNll();
  while (step_ < total) {
    if (stop != nullptr && stop->load()) break;
    nn::Rng rng = root_.Fork("batch").Fork(static_cast<uint64_t>(step_));
    model::SkillBatch b = data_.Sample(Split::kTrain, static_cast<int>(config_.batch_size()), &rng);
    nn::Tape tape;
    optimizer_->ZeroGrad();
    auto p = net_->Forward(tape, tape.Constant(b.prior_input), /*training=*/true);
    nn::Var loss = nn::Neg(nn::Mean(p.LogProb(tape.Constant(AtanhActions(b.actions[0])))));
    tape.Backward(loss);
    if (config_.grad_clip_norm() > 0)
      optim::ClipGradNorm(optimizer_->params(), config_.grad_clip_norm());
    optimizer_->Step();
    if (!std::isfinite(loss.scalar()))
      return InternalError("flat prior loss became non-finite at step " + std::to_string(step_));
    window += loss.scalar();
    ++window_steps;
    ++step_;
    if (step_ % config_.log_every() == 0 || step_ == total) {
      const bool validate = step_ % config_.validation_every() == 0 || step_ == total;
      if (validate) val = ValidationNll();
      SPIRL_RETURN_IF_ERROR(
          csv.Append({static_cast<double>(step_), window / window_steps, validate ? val : NAN}));
      spdlog::info("flat prior step {}/{}  nll {:.4f}{}", step_, total, window / window_steps,
                   validate ? fmt::format("  | val nll {:.4f}", val) : std::string());
      window = 0;
      window_steps = 0;
    }
  }
  SPIRL_RETURN_IF_ERROR(Save());
  return val;
}

}  // namespace spirl::learner
