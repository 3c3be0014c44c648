#include "learner/service/learner_daemon.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "common/config/service_config.h"
#include "common/io/counters.h"
#include "common/io/tensor_io.h"
#include "common/metrics/metrics_csv.h"
#include "common/net/endpoint_file.h"
#include "common/net/socket_security.h"
#include "env_spec/env_spec.h"
#include "learner/sac/q_health_monitor.h"

namespace spirl::learner {
namespace {

using Clock = std::chrono::steady_clock;

const std::vector<std::string>& Columns() {
  static const std::vector<std::string> columns = {
      "env_steps", "updates", "q", "critic_loss", "kl", "alpha", "updates_per_s", "env_steps_per_s",
      "staleness", "table_size", "policy_version",
      // Health signals of the window's updates (QHealthMonitor).
      "q_min", "q_max", "kl_std", "q_out_of_bounds_updates"};
  return columns;
}

constexpr char kCheckpointModelPrefix[] = "learner_checkpoint/";
constexpr int kBadRepliesInARow = 100;

constexpr char kHasOffsetCounter[] = "learner/has_offset";
// Checkpoints written before named counters held the counters as the columns of one 2 x 5
// float tensor (common/io/counters.h), in this order.
constexpr char kLegacyCounterTensor[] = "learner/counters";
const std::vector<std::string>& LegacyCounterOrder() {
  static const std::vector<std::string> order = {"learner/updates", "learner/env_steps",
                                                 "learner/env_step_offset", kHasOffsetCounter,
                                                 "learner/version"};
  return order;
}

}  // namespace

LearnerDaemon::LearnerDaemon(proto::ServiceConfig config, const LearnerDaemonOptions& options)
    : config_(std::move(config)), options_(options), root_(config_.train().run().seed()) {}

StatusOr<std::unique_ptr<LearnerDaemon>> LearnerDaemon::Create(
    proto::ServiceConfig config, const LearnerDaemonOptions& options) {
  SPIRL_RETURN_IF_ERROR(config::ValidateServiceConfig(&config));
  auto d = std::unique_ptr<LearnerDaemon>(new LearnerDaemon(std::move(config), options));
  const proto::TrainConfig& train = d->config_.train();
  d->fingerprint_ = config::ConfigFingerprint(d->config_);
  // The agent exactly as SacTrainer builds it: pretrained models, then the task's spec
  // (computed from the config; the learner builds no environment).
  SPIRL_ASSIGN_OR_RETURN(d->models_, LoadPretrainedModels(train));
  SPIRL_ASSIGN_OR_RETURN(envs::EnvSpec task, envs::EnvSpecFor(train));
  SPIRL_ASSIGN_OR_RETURN(d->agent_,
                         CreateSacAgent(train, d->models_, task.observation, task.action.dim));
  d->env_spec_ = MakeEnvSpec(train, d->models_, task.observation, d->agent_->action_dim());
  if (d->agent_->HasMixturePrior()) {
    // The actors warm up with the policy, which cannot copy a mixture's head.
    return InvalidArgumentError(
        "the pretrained prior is a Gaussian mixture (GMM): the distributed service does not "
        "support it yet (the warm-up from the prior and the policy's fit to its mode are in "
        "`spirl train` only); use `spirl train` or a Gaussian prior");
  }

  std::error_code ec;
  std::filesystem::create_directories(train.run().run_dir(), ec);
  if (ec)
    return InternalError("cannot create run directory " + train.run().run_dir() + ": " +
                         ec.message());
  if (options.resume) SPIRL_RETURN_IF_ERROR(d->LoadCheckpoint());

  const proto::LearnerServiceConfig& l = d->config_.learner();
  const proto::SecurityConfig& security = d->config_.security();
  SPIRL_RETURN_IF_ERROR(
      net::CheckBindAllowed(l.params_bind(), security).WithContext("learner.params_bind"));
  SPIRL_RETURN_IF_ERROR(
      net::CheckBindAllowed(l.snapshot_bind(), security).WithContext("learner.snapshot_bind"));
  net::SocketOptions server_curve, client_curve;
  SPIRL_RETURN_IF_ERROR(
      net::ApplyServerSecurity(security, &server_curve).WithContext("security.server_key"));
  SPIRL_RETURN_IF_ERROR(
      net::ApplyClientSecurity(security, &client_curve).WithContext("security.client_key"));
  SPIRL_ASSIGN_OR_RETURN(d->authenticator_, net::StartAuthenticator(security, options.context));
  SPIRL_ASSIGN_OR_RETURN(
      d->publisher_,
      ParameterPublisher::Bind({.params_bind = l.params_bind(),
                                .snapshot_bind = l.snapshot_bind(),
                                .max_message_bytes = d->config_.replay().max_message_bytes(),
                                .context = options.context,
                                .curve = server_curve}));
  if (options.resume) {
    // A learner that died after its checkpoint may have published up to
    // ceil(checkpoint_every / publish_every) more versions; start above all of them.
    d->version_ += (l.checkpoint_every() + l.publish_every() - 1) / l.publish_every();
  }
  // Version 1 is the prior-initialised policy; a resume continues above every earlier one.
  SPIRL_RETURN_IF_ERROR(d->PublishNext());
  if (!options.endpoint_file.empty()) {
    proto::Endpoints endpoints;
    endpoints.set_params(net::ConnectableEndpoint(d->params_endpoint()));
    endpoints.set_snapshot(net::ConnectableEndpoint(d->snapshot_endpoint()));
    SPIRL_RETURN_IF_ERROR(net::WriteEndpointFile(options.endpoint_file, endpoints));
  }
  SPIRL_ASSIGN_OR_RETURN(
      d->sampler_,
      ReplaySampler::Connect({.endpoint = l.replay(),
                              .env = d->env_spec_,
                              .config_fingerprint = d->fingerprint_,
                              .batch_size = train.agent().batch_size(),
                              .prefetch = l.prefetch(),
                              .silence = options.replay_silence,
                              .max_message_bytes = d->config_.replay().max_message_bytes(),
                              .context = options.context,
                              .curve = client_curve}));
  spdlog::info("learner: params on {}, snapshots on {}, replay at {} (fingerprint {}, version {})",
               d->params_endpoint(), d->snapshot_endpoint(), l.replay(), d->fingerprint_,
               d->version_);
  return d;
}

Status LearnerDaemon::PublishNext() {
  SPIRL_RETURN_IF_ERROR(publisher_->Publish(version_ + 1, static_cast<uint64_t>(updates_),
                                            static_cast<uint64_t>(env_steps_), agent_->policy()));
  ++version_;
  published_at_updates_ = updates_;
  return OkStatus();
}

Status LearnerDaemon::SaveAgent() {
  proto::TensorSet set;
  SPIRL_RETURN_IF_ERROR(io::PackTensors(agent_->CheckpointTensors(), &set));
  SPIRL_RETURN_IF_ERROR(io::PackCounters(agent_->CheckpointCounters(), &set));
  set.set_model("sac_agent");
  set.set_version(static_cast<uint64_t>(updates_));
  return io::SaveTensorSet(RunPath(kAgentFile), set);
}

std::vector<io::NamedCounter> LearnerDaemon::CheckpointCounters(int64_t* has_offset,
                                                                int64_t* version) {
  std::vector<io::NamedCounter> counters = {{"learner/updates", &updates_},
                                            {"learner/env_steps", &env_steps_},
                                            {"learner/env_step_offset", &env_step_offset_},
                                            {kHasOffsetCounter, has_offset},
                                            {"learner/version", version}};
  for (io::NamedCounter& c : agent_->CheckpointCounters()) counters.push_back(std::move(c));
  return counters;
}

std::map<std::string, int64_t> LearnerDaemon::CounterValues() {
  int64_t has_offset = has_offset_ ? 1 : 0, version = static_cast<int64_t>(version_);
  std::map<std::string, int64_t> values;
  for (const io::NamedCounter& c : CheckpointCounters(&has_offset, &version)) {
    values[c.name] = *c.value;
  }
  return values;
}

Status LearnerDaemon::SaveCheckpoint() {
  int64_t has_offset = has_offset_ ? 1 : 0, version = static_cast<int64_t>(version_);
  std::vector<io::NamedTensor> tensors = agent_->CheckpointTensors();
  nn::Matrix alpha_peak = agent_->AlphaPeakTensor();
  tensors.push_back({SacAgent::kAlphaPeakTensor, &alpha_peak});
  proto::TensorSet set;
  SPIRL_RETURN_IF_ERROR(io::PackTensors(tensors, &set));
  SPIRL_RETURN_IF_ERROR(io::PackCounters(CheckpointCounters(&has_offset, &version), &set));
  set.set_model(kCheckpointModelPrefix + fingerprint_);
  set.set_version(static_cast<uint64_t>(updates_));
  SPIRL_RETURN_IF_ERROR(io::SaveTensorSet(RunPath(kLearnerCheckpointFile), set));
  checkpointed_at_updates_ = updates_;
  checkpointed_version_ = version_;
  spdlog::info("learner checkpoint at {} updates ({} env steps, version {})", updates_, env_steps_,
               version_);
  return OkStatus();
}

Status LearnerDaemon::LoadCheckpoint() {
  const std::string path = RunPath(kLearnerCheckpointFile);
  if (!std::filesystem::exists(path))
    return NotFoundError("--resume: no learner checkpoint at " + path);
  SPIRL_ASSIGN_OR_RETURN(proto::TensorSet set, io::LoadTensorSet(path));
  if (set.model() != kCheckpointModelPrefix + fingerprint_) {
    return FailedPreconditionError("--resume: " + path + " was written under another config (" +
                                   set.model() + ", this config is " + kCheckpointModelPrefix +
                                   fingerprint_ +
                                   "): the environment, agent or replay ratio differ");
  }
  // A checkpoint from before named counters: its counter tensors become named counters.
  int64_t has_offset = 0, version = 0;
  std::vector<io::NamedCounter> counters = CheckpointCounters(&has_offset, &version);
  std::vector<std::string> agent_counter_names;
  for (const io::NamedCounter& c : agent_->CheckpointCounters()) {
    agent_counter_names.push_back(c.name);
  }
  SPIRL_RETURN_IF_ERROR(
      io::UpgradeLegacyCounterColumns(&set, kLegacyCounterTensor, LegacyCounterOrder())
          .WithContext(path));
  SPIRL_RETURN_IF_ERROR(
      io::UpgradeLegacyCounterTensors(&set, agent_counter_names).WithContext(path));
  std::vector<io::NamedTensor> tensors = agent_->CheckpointTensors();
  nn::Matrix alpha_peak(1, 1);  // checkpoints before it: the resumed alpha
  const bool has_alpha_peak = io::HasTensor(set, SacAgent::kAlphaPeakTensor);
  if (has_alpha_peak) tensors.push_back({SacAgent::kAlphaPeakTensor, &alpha_peak});
  SPIRL_RETURN_IF_ERROR(io::UnpackTensors(set, tensors).WithContext(path));
  SPIRL_RETURN_IF_ERROR(io::UnpackCounters(set, counters).WithContext(path));
  agent_->RestoreAlphaPeak(has_alpha_peak ? &alpha_peak : nullptr);
  if (has_offset > 1) {
    return InvalidArgumentError(path + ": counter \"" + kHasOffsetCounter + "\" is " +
                                std::to_string(has_offset) + ", not 0 or 1");
  }
  has_offset_ = has_offset != 0;
  version_ = static_cast<uint64_t>(version);
  spdlog::info("learner resumed from {} at {} updates, {} env steps, version {}", path, updates_,
               env_steps_, version_);
  return OkStatus();
}

StatusOr<LearnerRunResult> LearnerDaemon::Run(const std::atomic<bool>* stop) {
  SPIRL_ASSIGN_OR_RETURN(
      metrics::MetricsCsv csv,
      updates_ > 0 ? metrics::MetricsCsv::Resume(RunPath(kLearnerMetricsFile), Columns(),
                                                 static_cast<double>(env_steps_))
                   : metrics::MetricsCsv::Create(RunPath(kLearnerMetricsFile), Columns()));
  const proto::LearnerServiceConfig& l = config_.learner();
  const int64_t budget = static_cast<int64_t>(config_.train().env_steps());
  const uint64_t metrics_every = std::max<uint64_t>(1, options_.metrics_every);
  SacMetrics window;
  QHealthMonitor q_health;
  double window_staleness = 0;
  int64_t window_updates = 0, interval_start_steps = env_steps_;
  uint64_t table_size = 0;
  auto interval_start = Clock::now();
  auto write_row = [&]() -> Status {
    const double seconds =
        std::max(1e-9, std::chrono::duration<double>(Clock::now() - interval_start).count());
    const double n = static_cast<double>(std::max<int64_t>(1, window_updates));
    const double ups = window_updates / seconds,
                 eps = (env_steps_ - interval_start_steps) / seconds;
    SPIRL_RETURN_IF_ERROR(csv.Append(
        {static_cast<double>(env_steps_), static_cast<double>(updates_), window.q / n,
         window.critic_loss / n, window.divergence / n, agent_->alpha(), ups, eps,
         window_staleness / n, static_cast<double>(table_size), static_cast<double>(version_),
         q_health.q_min(), q_health.q_max(), q_health.divergence_std(),
         static_cast<double>(q_health.out_of_bounds_updates())}));
    spdlog::info(
        "env steps {}/{}  updates {}  q {:.2f} in [{:.2f}, {:.2f}]  critic {:.4f}  kl {:.3f} (sd "
        "{:.3f})  alpha {:.4f}  staleness {:.1f}  | {:.0f} updates/s {:.0f} env steps/s  table {}  "
        "version {}{}",
        env_steps_, budget, updates_, window.q / n, q_health.q_min(), q_health.q_max(),
        window.critic_loss / n, window.divergence / n, q_health.divergence_std(), agent_->alpha(),
        window_staleness / n, ups, eps, table_size, version_, PriorCacheLogSuffix(*agent_));
    window = SacMetrics{};
    q_health.NewWindow();
    window_staleness = 0;
    window_updates = 0;
    interval_start = Clock::now();
    interval_start_steps = env_steps_;
    return OkStatus();
  };

  LearnerRunResult result;
  int bad_in_a_row = 0;
  while (!(updates_ > 0 && env_steps_ >= budget)) {
    if (stop != nullptr && stop->load()) break;
    publisher_->ServeRequests();
    // Short slices, so snapshot requests and the stop flag are seen while the replay waits.
    const auto wait_start = Clock::now();
    StatusOr<SampledBatch> next =
        sampler_->Next(wait_start + std::chrono::milliseconds(5), version_);
    if (has_offset_)
      result.replay_wait_s += std::chrono::duration<double>(Clock::now() - wait_start).count();
    if (!next.ok()) {
      switch (next.status().code()) {
        case StatusCode::kUnavailable:
          continue;  // nothing yet
        case StatusCode::kInvalidArgument:
          spdlog::warn("learner: {}", next.status().ToString());
          if (++bad_in_a_row >= kBadRepliesInARow) {
            return DataLossError(std::to_string(bad_in_a_row) +
                                 " bad replay replies in a row; last: " + next.status().message());
          }
          continue;
        default:
          return next.status();
      }
    }
    bad_in_a_row = 0;
    const SampledBatch& b = *next;
    if (!has_offset_) {
      env_step_offset_ = static_cast<int64_t>(b.inserted_env_steps);
      has_offset_ = true;
      spdlog::info("learner: first batch; {} env steps of warm-up in the replay", env_step_offset_);
    }
    nn::Rng rng = root_.Fork("update").Fork(static_cast<uint64_t>(updates_));
    SacMetrics m = agent_->Update(b.batch, &rng, agent_->PolicyUpdates(updates_));
    if (!std::isfinite(m.critic_loss) || !std::isfinite(m.policy_loss)) {
      return InternalError("SAC update " + std::to_string(updates_) +
                           " produced a non-finite loss");
    }
    if (std::optional<std::string> warning = q_health.Record(*agent_, m, updates_)) {
      spdlog::warn("learner: {}", *warning);
    }
    if (q_health.exhausted() && config_.train().stop_on_q_out_of_bounds()) {
      SPIRL_RETURN_IF_ERROR(SaveCheckpoint());
      return FailedPreconditionError(q_health.StopMessage() + " (checkpoint written)");
    }
    ++updates_;
    env_steps_ =
        std::max(env_steps_, static_cast<int64_t>(b.inserted_env_steps) - env_step_offset_);
    table_size = b.table_size;
    window.q += m.q;
    window.critic_loss += m.critic_loss;
    window.divergence += m.divergence;
    double staleness = 0;
    for (uint64_t v : b.policy_version)
      staleness += static_cast<double>(version_) - static_cast<double>(v);
    window_staleness +=
        b.policy_version.empty() ? 0.0 : staleness / static_cast<double>(b.policy_version.size());
    ++window_updates;
    if (updates_ % l.publish_every() == 0) SPIRL_RETURN_IF_ERROR(PublishNext());
    if (static_cast<uint64_t>(updates_) % l.checkpoint_every() == 0)
      SPIRL_RETURN_IF_ERROR(SaveCheckpoint());
    if (static_cast<uint64_t>(updates_) % metrics_every == 0) SPIRL_RETURN_IF_ERROR(write_row());
  }
  result.budget_reached = updates_ > 0 && env_steps_ >= budget;
  if (window_updates > 0) SPIRL_RETURN_IF_ERROR(write_row());
  if (result.budget_reached && published_at_updates_ != updates_)
    SPIRL_RETURN_IF_ERROR(PublishNext());
  publisher_->ServeRequests();
  if (checkpointed_at_updates_ != updates_ || checkpointed_version_ != version_)
    SPIRL_RETURN_IF_ERROR(SaveCheckpoint());
  if (result.budget_reached) SPIRL_RETURN_IF_ERROR(SaveAgent());
  result.env_steps = env_steps_;
  result.updates = updates_;
  result.version = version_;
  return result;
}

}  // namespace spirl::learner
