#include "learner/pretrain/pretrainer.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include "common/config/text_config.h"
#include "common/io/counters.h"
#include "common/io/tensor_io.h"
#include "common/model/skill_model_io.h"
#include "common/nn/parameter_io.h"
#include "common/optim/clip_grad_norm.h"
#include "learner/pretrain/ordered_prefetcher.h"
#include "learner/pretrain/pretrain_config.h"

namespace spirl::learner {
namespace {

constexpr char kCheckpointFile[] = "checkpoint.spirlts";
constexpr char kConfigFile[] = "config.pbtxt";
constexpr char kMetricsFile[] = "metrics.csv";

const std::vector<std::string>& MetricColumns() {
  static const std::vector<std::string> columns = {"step",
                                                   "train_reconstruction",
                                                   "train_kl",
                                                   "train_prior_nll",
                                                   "train_total",
                                                   "val_reconstruction",
                                                   "val_kl",
                                                   "val_prior_nll",
                                                   "val_baseline_reconstruction",
                                                   "steps_per_s",
                                                   "elapsed_s"};
  return columns;
}

std::string FormatDuration(double seconds) {
  const int s = static_cast<int>(seconds);
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof(buf), "%dh%02dm", s / 3600, (s / 60) % 60);
  } else {
    std::snprintf(buf, sizeof(buf), "%dm%02ds", s / 60, s % 60);
  }
  return buf;
}

double ReconstructionOf(const std::vector<nn::Matrix>& actions, const nn::Vector& prediction) {
  double sq = 0;
  int64_t n = 0;
  for (const nn::Matrix& a : actions) {
    sq += (a.colwise() - prediction).squaredNorm();
    n += a.size();
  }
  return 0.5 * sq / static_cast<double>(n);
}

}  // namespace

Pretrainer::Pretrainer(proto::PretrainConfig config, SkillWindowDataset data)
    : config_(std::move(config)), data_(std::move(data)), root_rng_(config_.run().seed()) {
  nn::Rng init_rng = root_rng_.Fork("init");
  model_ = std::make_unique<model::SkillModel>(
      config_.model(),
      model::SkillModelDims{.action_dim = data_.action_dim(),
                            .prior_input_dim = data_.prior_dim(),
                            .decoder_state_dim = data_.decoder_state_dim()},
      &init_rng);
  optimizer_ = std::make_unique<optim::RAdam>(model_->Parameters(),
                                              optim::RAdamOptions{.lr = config_.learning_rate()});
  if (config_.run().threads() == 2) side_thread_ = std::make_unique<SideThread>();
}

StatusOr<std::unique_ptr<Pretrainer>> Pretrainer::Create(proto::PretrainConfig config,
                                                         bool resume) {
  // The dataset's domain picks the default prior inputs.
  SPIRL_RETURN_IF_ERROR(ResolvePretrainConfig(&config).status());

  const auto& m = config.model();
  WindowDatasetOptions options{
      .horizon = static_cast<int>(m.horizon()),
      .prior_parts = {m.prior_obs_parts().begin(), m.prior_obs_parts().end()},
      .decoder_parts = {m.decoder_obs_parts().begin(), m.decoder_obs_parts().end()},
      .closed_loop = m.decoder() == proto::SkillModelConfig::CLOSED_LOOP,
      .validation_fraction = config.validation_fraction(),
      .split_seed = config.run().seed()};
  SPIRL_ASSIGN_OR_RETURN(SkillWindowDataset data,
                         SkillWindowDataset::Load(config.dataset(), options));
  spdlog::info(
      "dataset {}: {} train / {} validation episodes, {} / {} windows; action_dim {}, prior input "
      "{}",
      config.dataset(), data.num_episodes(Split::kTrain), data.num_episodes(Split::kValidation),
      data.num_windows(Split::kTrain), data.num_windows(Split::kValidation), data.action_dim(),
      data.prior_dim());

  std::error_code ec;
  std::filesystem::create_directories(config.run().run_dir(), ec);
  if (ec)
    return InternalError("cannot create run directory " + config.run().run_dir() + ": " +
                         ec.message());

  auto trainer = std::unique_ptr<Pretrainer>(new Pretrainer(config, std::move(data)));
  const std::string config_path = trainer->RunPath(kConfigFile);
  if (resume) {
    SPIRL_ASSIGN_OR_RETURN(auto stored, config::LoadTextConfig<proto::PretrainConfig>(config_path));
    // Only the step budget (to train longer) and the thread count (same results) may change.
    stored.set_steps(config.steps());
    stored.mutable_run()->set_threads(config.run().threads());
    if (config::PrintTextConfig(stored) != config::PrintTextConfig(config)) {
      return FailedPreconditionError("--resume: the config differs from the run's " + config_path +
                                     " (" + config::DescribeConfigDifferences(stored, config) +
                                     "; only `steps` and `run.threads` may change)");
    }
    SPIRL_RETURN_IF_ERROR(trainer->LoadCheckpoint());
  }
  SPIRL_RETURN_IF_ERROR(config::SaveTextConfig(config_path, config));
  return trainer;
}

model::SkillBatch Pretrainer::MakeBatch(int64_t step) const {
  nn::Rng rng = root_rng_.Fork("batch").Fork(static_cast<uint64_t>(step));
  return data_.Sample(Split::kTrain, static_cast<int>(config_.batch_size()), &rng);
}

SkillLossMeans Pretrainer::TrainStep(int64_t step, const model::SkillBatch& batch) {
  nn::Rng noise = root_rng_.Fork("noise").Fork(static_cast<uint64_t>(step));
  optimizer_->ZeroGrad();
  const model::SkillLossValues losses =
      model_->LossAndBackward(batch, config_.beta(), &noise, side_thread_.get());
  if (config_.grad_clip_norm() > 0)
    optim::ClipGradNorm(optimizer_->params(), config_.grad_clip_norm());
  optimizer_->Step();
  return SkillLossMeans{losses.reconstruction, losses.kl, losses.prior_nll, losses.total,
                        ReconstructionOf(batch.actions, data_.mean_action())};
}

SkillLossMeans Pretrainer::Validate() {
  SkillLossMeans mean;
  const int n = static_cast<int>(config_.validation_batches());
  const Split split =
      data_.num_windows(Split::kValidation) > 0 ? Split::kValidation : Split::kTrain;
  for (int i = 0; i < n; ++i) {
    nn::Rng rng = root_rng_.Fork("validation").Fork(static_cast<uint64_t>(i));
    model::SkillBatch batch = data_.Sample(split, static_cast<int>(config_.batch_size()), &rng);
    nn::Tape tape;
    model::SkillLosses l = model_->Loss(tape, batch, config_.beta(), &rng, /*training=*/false);
    mean.reconstruction += l.reconstruction.scalar() / n;
    mean.kl += l.kl.scalar() / n;
    mean.prior_nll += l.prior_nll.scalar() / n;
    mean.total += l.total.scalar() / n;
    mean.baseline_reconstruction += ReconstructionOf(batch.actions, data_.mean_action()) / n;
  }
  return mean;
}

Status Pretrainer::SaveCheckpoint() {
  std::vector<io::NamedTensor> tensors = nn::ValuesAsNamedTensors(model_->State());
  for (auto& t : nn::MatricesAsNamedTensors(optimizer_->State(), "optimizer")) tensors.push_back(t);
  proto::TensorSet set;
  SPIRL_RETURN_IF_ERROR(io::PackTensors(tensors, &set));
  SPIRL_RETURN_IF_ERROR(
      io::PackCounters(io::CountersUnderPrefix(optimizer_->Counters(), "optimizer"), &set));
  set.set_model("skill_pretrain_checkpoint");
  set.set_version(static_cast<uint64_t>(step_));
  SPIRL_RETURN_IF_ERROR(io::SaveTensorSet(RunPath(kCheckpointFile), set));
  proto::SkillModelSpec spec = Spec();
  return model::SaveSkillModel(config_.run().run_dir(), spec, model_.get());
}

Status Pretrainer::LoadCheckpoint() {
  SPIRL_ASSIGN_OR_RETURN(proto::TensorSet set, io::LoadTensorSet(RunPath(kCheckpointFile)));
  std::vector<io::NamedTensor> tensors = nn::ValuesAsNamedTensors(model_->State());
  for (auto& t : nn::MatricesAsNamedTensors(optimizer_->State(), "optimizer")) tensors.push_back(t);
  // A checkpoint from before named counters holds the step counts as float tensors.
  const std::vector<io::NamedCounter> counters =
      io::CountersUnderPrefix(optimizer_->Counters(), "optimizer");
  std::vector<std::string> counter_names;
  for (const io::NamedCounter& c : counters) counter_names.push_back(c.name);
  SPIRL_RETURN_IF_ERROR(
      io::UpgradeLegacyCounterTensors(&set, counter_names).WithContext(RunPath(kCheckpointFile)));
  SPIRL_RETURN_IF_ERROR(io::UnpackTensors(set, tensors).WithContext(RunPath(kCheckpointFile)));
  SPIRL_RETURN_IF_ERROR(io::UnpackCounters(set, counters).WithContext(RunPath(kCheckpointFile)));
  SPIRL_RETURN_IF_ERROR(optimizer_->ValidateState().WithContext(RunPath(kCheckpointFile)));
  step_ = static_cast<int64_t>(set.version());
  spdlog::info("resumed from {} at step {}", RunPath(kCheckpointFile), step_);
  return OkStatus();
}

proto::SkillModelSpec Pretrainer::Spec() const {
  proto::SkillModelSpec spec;
  *spec.mutable_model() = config_.model();
  spec.set_domain(data_.domain());
  spec.set_action_dim(data_.action_dim());
  spec.set_prior_input_dim(data_.prior_dim());
  spec.set_decoder_state_dim(data_.decoder_state_dim());
  spec.set_dataset(config_.dataset());
  spec.set_steps(static_cast<uint64_t>(step_));
  return spec;
}

StatusOr<SkillLossMeans> Pretrainer::Run(const std::atomic<bool>* stop) {
  const int64_t total = static_cast<int64_t>(config_.steps());
  SPIRL_ASSIGN_OR_RETURN(metrics::MetricsCsv csv,
                         step_ > 0
                             ? metrics::MetricsCsv::Resume(RunPath(kMetricsFile), MetricColumns(),
                                                           static_cast<double>(step_))
                             : metrics::MetricsCsv::Create(RunPath(kMetricsFile), MetricColumns()));
  OrderedPrefetcher<model::SkillBatch> batches([this](int64_t k) { return MakeBatch(k); }, step_,
                                               /*capacity=*/4,
                                               /*use_thread=*/!config_.inline_loading());
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto interval_start = start;
  const int64_t first_step = step_;
  SkillLossMeans window;
  int window_steps = 0;
  SkillLossMeans last_validation = {NAN, NAN, NAN, NAN, NAN};
  while (step_ < total) {
    if (stop != nullptr && stop->load()) {
      SPIRL_RETURN_IF_ERROR(SaveCheckpoint());
      return CancelledError("stopped at step " + std::to_string(step_) +
                            "; checkpoint written, resume with --resume");
    }
    model::SkillBatch batch = batches.Next();
    SkillLossMeans l = TrainStep(step_, batch);
    if (!std::isfinite(l.total)) {
      return InternalError(
          "loss became non-finite at step " + std::to_string(step_) +
          " (try grad_clip_norm or a lower learning_rate); last checkpoint is intact");
    }
    ++step_;
    window.reconstruction += l.reconstruction;
    window.kl += l.kl;
    window.prior_nll += l.prior_nll;
    window.total += l.total;
    ++window_steps;

    const bool log_now = step_ % config_.log_every() == 0 || step_ == total;
    if (!log_now) continue;
    const bool validate_now = step_ % config_.validation_every() == 0 || step_ == total;
    SkillLossMeans val = {NAN, NAN, NAN, NAN, NAN};
    if (validate_now) last_validation = val = Validate();
    const auto now = Clock::now();
    const double interval = std::chrono::duration<double>(now - interval_start).count();
    const double elapsed = std::chrono::duration<double>(now - start).count();
    const double rate = window_steps / std::max(interval, 1e-9);
    const double overall_rate = (step_ - first_step) / std::max(elapsed, 1e-9);
    const double n = window_steps;
    SPIRL_RETURN_IF_ERROR(
        csv.Append({static_cast<double>(step_), window.reconstruction / n, window.kl / n,
                    window.prior_nll / n, window.total / n, val.reconstruction, val.kl,
                    val.prior_nll, val.baseline_reconstruction, rate, elapsed}));
    spdlog::info("step {}/{}  rec {:.5f}  kl {:.3f}  prior_nll {:.3f}{}  | {:.1f} steps/s  ETA {}",
                 step_, total, window.reconstruction / n, window.kl / n, window.prior_nll / n,
                 validate_now
                     ? fmt::format("  | val rec {:.5f} (mean-action {:.5f}) prior_nll {:.3f}",
                                   val.reconstruction, val.baseline_reconstruction, val.prior_nll)
                     : std::string(),
                 rate, FormatDuration((total - step_) / std::max(overall_rate, 1e-9)));
    window = SkillLossMeans{};
    window_steps = 0;
    interval_start = now;
    if (step_ % config_.checkpoint_every() == 0 || step_ == total)
      SPIRL_RETURN_IF_ERROR(SaveCheckpoint());
  }
  if (std::isnan(last_validation.total)) last_validation = Validate();
  return last_validation;
}

}  // namespace spirl::learner
