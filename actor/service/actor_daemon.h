#pragma once
// ActorDaemon: `spirl actor CONFIG` — one actor process of the distributed service.
//   ParameterClient (latest snapshot -> PolicyNet) -> BatchedSkillRollout (actor.envs envs)
//     -> TransitionBlock -> InsertBatch of actor.batch_transitions -> ReplayWriter -> replay
// It waits for the replay's handshake and the learner's first snapshot (logging while it
// waits), then steps until the stop flag is raised or max_env_steps is reached; when the
// writer's pending queue is full it stops stepping and only serves the socket
// (backpressure). On stop it sends what is left and waits briefly for the acks.
// Threading: Run blocks the calling thread; the stop flag may be set from any thread or a
// signal handler.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "actor/service/batched_skill_rollout.h"
#include "actor/service/n_step_assembler.h"
#include "actor/service/parameter_client.h"
#include "actor/service/replay_writer.h"
#include "common/model/actor_models.h"
#include "proto/service.pb.h"

namespace spirl::actor {

struct ActorDaemonOptions {
  proto::ServiceConfig config;  // validated (config::LoadServiceConfig)
  int index = 0;                // actor index: client id "actor-<index>", seed stream
  uint64_t max_env_steps = 0;   // stop after this many low-level steps (0 = until stopped)
  std::chrono::milliseconds log_every{10000};
  std::chrono::milliseconds reply_timeout{2000};  // ReplayWriter's
  zmq::context_t* context = nullptr;
};

struct ActorDaemonStats {
  int64_t env_steps = 0;
  int64_t transitions = 0;
  int64_t episodes = 0;
  uint64_t policy_version = 0;
  uint64_t snapshots_loaded = 0;
  uint64_t snapshots_rejected = 0;
  double backpressure_s = 0;  // time spent not stepping because the queue was full
};

class ActorDaemon {
 public:
  // Loads the models and environments and creates the sockets. Errors: bad model files or
  // endpoints (named).
  static StatusOr<std::unique_ptr<ActorDaemon>> Create(ActorDaemonOptions options);

  // Runs until `stop` or max_env_steps. Errors: FailedPrecondition when the replay refuses
  // the handshake (its reason), Internal when it rejects a batch; OK after a clean stop.
  Status Run(const std::atomic<bool>& stop);

  const std::string& client_id() const { return client_id_; }
  const ActorDaemonStats& stats() const { return stats_; }
  const ReplayWriter& writer() const { return *writer_; }

 private:
  explicit ActorDaemon(ActorDaemonOptions options) : options_(std::move(options)) {}
  void PollParameters(std::chrono::milliseconds timeout);
  Status SendFullBatches(bool include_partial);

  ActorDaemonOptions options_;
  std::string client_id_;
  model::ActorModels models_;
  std::unique_ptr<BatchedSkillRollout> rollout_;
  std::unique_ptr<ReplayWriter> writer_;
  std::unique_ptr<ParameterClient> params_;
  TransitionBlock block_;  // transitions ready to send
  // train.n_step_targets > 1: the rollout's one-step transitions, assembled into block_.
  std::optional<NStepAssembler> n_step_;
  TransitionBlock one_step_;
  ActorDaemonStats stats_;
};

}  // namespace spirl::actor
