#include "actor/service/actor_daemon.h"

#include <spdlog/spdlog.h>

#include "actor/service/policy_snapshot.h"
#include "common/config/service_config.h"
#include "common/net/socket_security.h"

namespace spirl::actor {
namespace {
using Clock = std::chrono::steady_clock;
double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }
}  // namespace

StatusOr<std::unique_ptr<ActorDaemon>> ActorDaemon::Create(ActorDaemonOptions options) {
  auto d = std::unique_ptr<ActorDaemon>(new ActorDaemon(std::move(options)));
  const proto::ServiceConfig& config = d->options_.config;
  d->client_id_ = "actor-" + std::to_string(d->options_.index);
  SPIRL_ASSIGN_OR_RETURN(
      std::unique_ptr<envs::EnvBatch> envs,
      BatchedSkillRollout::MakeEnvs(config.train(), static_cast<int>(config.actor().envs())));
  SPIRL_ASSIGN_OR_RETURN(
      d->models_,
      model::BuildActorModels(config.train(), envs->observation_spec(), envs->action_spec().dim));
  SPIRL_ASSIGN_OR_RETURN(d->rollout_,
                         BatchedSkillRollout::Create(
                             std::move(envs), d->models_.policy.get(), d->models_.skill.model.get(),
                             RolloutOptions{.seed = config.train().run().seed(),
                                            .stream = static_cast<uint64_t>(d->options_.index)}));
  d->block_ = TransitionBlock(d->rollout_->obs_dim(), d->rollout_->action_dim());
  if (config.train().n_step_targets() > 1) {
    d->one_step_ = d->block_;
    d->n_step_.emplace(static_cast<int>(config.train().n_step_targets()),
                       config.train().agent().gamma(), d->rollout_->num_envs(),
                       d->rollout_->obs_dim(), d->rollout_->action_dim());
  }
  net::SocketOptions curve;
  SPIRL_RETURN_IF_ERROR(
      net::ApplyClientSecurity(config.security(), &curve).WithContext("security.client_key"));
  SPIRL_ASSIGN_OR_RETURN(d->writer_,
                         ReplayWriter::Create(ReplayWriterOptions{
                             .endpoint = config.actor().replay(),
                             .client_id = d->client_id_,
                             .role = proto::ACTOR,
                             .env = d->models_.env_spec,
                             .config_fingerprint = config::ConfigFingerprint(config),
                             .max_pending_batches = config.actor().max_pending_batches(),
                             .resend_window = config.actor().resend_window(),
                             .nominal_batch_transitions = config.actor().batch_transitions(),
                             .reply_timeout = d->options_.reply_timeout,
                             .context = d->options_.context,
                             .curve = curve}));
  SPIRL_ASSIGN_OR_RETURN(d->params_, ParameterClient::Create(ParameterClientOptions{
                                         .params = config.actor().params(),
                                         .snapshot = config.actor().snapshot(),
                                         .context = d->options_.context,
                                         .curve = curve}));
  return d;
}

void ActorDaemon::PollParameters(std::chrono::milliseconds timeout) {
  std::optional<proto::ParameterSnapshot> snapshot = params_->Poll(timeout);
  if (!snapshot) return;
  Status s = LoadPolicySnapshot(*snapshot, models_.policy.get());
  if (!s.ok()) {
    ++stats_.snapshots_rejected;
    spdlog::error("{}: rejected a snapshot, keeping version {}: {}", client_id_,
                  stats_.policy_version, s.ToString());
    return;
  }
  ++stats_.snapshots_loaded;
  stats_.policy_version = snapshot->version();
  spdlog::debug("{}: policy version {} ({} learner updates)", client_id_, snapshot->version(),
                snapshot->updates());
}

Status ActorDaemon::SendFullBatches(bool include_partial) {
  const int per_batch = static_cast<int>(options_.config.actor().batch_transitions());
  while (writer_->CanEnqueue() &&
         (block_.size() >= per_batch || (include_partial && block_.size() > 0))) {
    SPIRL_RETURN_IF_ERROR(writer_->Enqueue(block_.TakeBatch(std::min(per_batch, block_.size()))));
  }
  return OkStatus();
}

Status ActorDaemon::Run(const std::atomic<bool>& stop) {
  // 1. The replay's handshake (a refusal ends the actor with the replay's reason).
  auto last_log = Clock::now();
  const auto start_wait = Clock::now();
  while (!stop.load()) {
    Status s = writer_->Connect(std::chrono::milliseconds(500));
    if (s.ok()) break;
    if (s.code() != StatusCode::kUnavailable) return s;
    if (Clock::now() - last_log > options_.log_every / 2) {
      spdlog::info("{}: waiting for the replay at {} ({:.0f} s)", client_id_,
                   options_.config.actor().replay(), Seconds(Clock::now() - start_wait));
      last_log = Clock::now();
    }
  }
  // 2. The learner's first snapshot (version 1 is the prior-initialised policy).
  while (!stop.load() && stats_.snapshots_loaded == 0) {
    PollParameters(std::chrono::milliseconds(200));
    SPIRL_RETURN_IF_ERROR(writer_->Pump(std::chrono::milliseconds(0)));
    if (stats_.snapshots_loaded == 0 && Clock::now() - last_log > options_.log_every / 2) {
      spdlog::info("{}: waiting for the learner's first parameter snapshot from {} ({:.0f} s)",
                   client_id_, options_.config.actor().snapshot(),
                   Seconds(Clock::now() - start_wait));
      last_log = Clock::now();
    }
  }
  if (stop.load()) return OkStatus();
  spdlog::info("{}: acting with policy version {} in {} environments", client_id_,
               stats_.policy_version, rollout_->num_envs());

  // 3. Act.
  const uint64_t max_steps = options_.max_env_steps;
  auto interval_start = Clock::now();
  int64_t interval_steps = 0;
  uint64_t step_calls = 0;
  while (!stop.load() &&
         (max_steps == 0 || static_cast<uint64_t>(rollout_->env_steps()) < max_steps)) {
    if (step_calls % static_cast<uint64_t>(rollout_->horizon()) == 0)
      PollParameters(std::chrono::milliseconds(0));
    if (writer_->CanEnqueue()) {
      if (n_step_) {
        rollout_->Step(stats_.policy_version, &one_step_);
        n_step_->Add(&one_step_, &block_);
      } else {
        rollout_->Step(stats_.policy_version, &block_);
      }
      ++step_calls;
      interval_steps += rollout_->num_envs();
      SPIRL_RETURN_IF_ERROR(SendFullBatches(/*include_partial=*/false));
      SPIRL_RETURN_IF_ERROR(writer_->Pump(std::chrono::milliseconds(0)));
    } else {
      const auto t0 = Clock::now();
      SPIRL_RETURN_IF_ERROR(writer_->Pump(std::chrono::milliseconds(50)));
      SPIRL_RETURN_IF_ERROR(SendFullBatches(false));
      stats_.backpressure_s += Seconds(Clock::now() - t0);
    }
    if (Clock::now() - interval_start >= options_.log_every) {
      const double s = Seconds(Clock::now() - interval_start);
      const ReplayWriterStats& w = writer_->stats();
      spdlog::info(
          "{}: {} env steps ({:.0f}/s), {} episodes, policy v{}, acked seq {}, pending {}, paused "
          "{:.1f} s",
          client_id_, rollout_->env_steps(), interval_steps / s, rollout_->episodes(),
          stats_.policy_version, w.acked_sequence, writer_->pending(), stats_.backpressure_s);
      interval_start = Clock::now();
      interval_steps = 0;
    }
    stats_.env_steps = rollout_->env_steps();
    stats_.transitions = rollout_->transitions();
    stats_.episodes = rollout_->episodes();
  }
  // 4. Hand over what is left (transitions of unfinished skills are dropped; n-step
  // transitions still waiting for their later skills go with the skills they have).
  if (n_step_) n_step_->Flush(&block_);
  SPIRL_RETURN_IF_ERROR(SendFullBatches(/*include_partial=*/true));
  Status flushed = writer_->Flush(std::chrono::milliseconds(2000));
  if (flushed.code() == StatusCode::kFailedPrecondition || flushed.code() == StatusCode::kInternal)
    return flushed;
  if (!flushed.ok()) {
    spdlog::info(
        "{}: stopping with {} batches unacknowledged (the replay holds them back or is away)",
        client_id_, writer_->pending());
  }
  const ReplayWriterStats& w = writer_->stats();
  spdlog::info("{}: stopped after {} env steps, {} transitions, {} batches acknowledged, {} lost",
               client_id_, rollout_->env_steps(), rollout_->transitions(), w.acked_sequence,
               w.lost_batches);
  return OkStatus();
}

}  // namespace spirl::actor
