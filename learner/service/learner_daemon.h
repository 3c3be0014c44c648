#pragma once
// LearnerDaemon: `spirl learner`, the learner of the distributed service:
//   ReplaySampler.Next (prefetched batches) -> SacAgent::Update -> every publish_every updates
//     ParameterPublisher.Publish -> every checkpoint_every updates the checkpoint -> metrics
// The agent is built exactly as `spirl train` builds it (learner/sac/agent_factory.h: same
// pretrained models, same seed) and update k draws its noise from
// Rng(run.seed).Fork("update").Fork(k), as SacTrainer does, so a resume continues the same
// streams. Env steps (metrics, train.env_steps budget) count low-level steps after warm-up:
// the replay's inserted_env_steps minus its value at the first update.
// Files in run.run_dir: learner_metrics.csv (a row every metrics_every updates, flushed),
// learner_checkpoint.spirlts (atomic: agent tensors; counters by name: updates, env steps,
// warm-up offset, snapshot version, optimiser steps; config fingerprint in the set's model
// field; a checkpoint with the older "learner/counters" float tensor still loads),
// agent.spirlts at the end of the budget (as SacTrainer::SaveAgent).
// Snapshot versions: 1 is the initial (prior-initialised) policy, served from Create on; a
// resume publishes at once a version above any the previous process can have published
// (checkpointed version + ceil(checkpoint_every / publish_every) + 1), so versions strictly
// increase across restarts, crashes included.
// Threading: Run on one thread; `stop` may be set from any thread (or a signal handler).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "common/io/counters.h"
#include "common/net/zap_authenticator.h"
#include "learner/sac/agent_factory.h"
#include "learner/sac/sac_agent.h"
#include "learner/service/parameter_publisher.h"
#include "learner/service/replay_sampler.h"
#include "proto/service.pb.h"

namespace spirl::learner {

inline constexpr char kLearnerCheckpointFile[] = "learner_checkpoint.spirlts";
inline constexpr char kLearnerMetricsFile[] = "learner_metrics.csv";
inline constexpr char kAgentFile[] = "agent.spirlts";

struct LearnerDaemonOptions {
  bool resume = false;            // restore <run_dir>/learner_checkpoint.spirlts
  std::string endpoint_file;      // written (proto::Endpoints{params, snapshot}) once bound
  uint64_t metrics_every = 1000;  // updates between metrics rows
  std::chrono::milliseconds replay_silence{
      std::chrono::seconds(5)};       // see ReplaySamplerOptions::silence
  zmq::context_t* context = nullptr;  // nullptr = net::DefaultContext()
};

// How a Run ended.
struct LearnerRunResult {
  bool budget_reached = false;  // false: stopped by the flag
  int64_t env_steps = 0;
  int64_t updates = 0;
  uint64_t version = 0;
  // Seconds spent waiting for the replay after the first batch arrived (how much of the
  // round trip the prefetch did not hide).
  double replay_wait_s = 0;
};

class LearnerDaemon {
 public:
  // Validates `config` (config::ValidateServiceConfig), loads the pretrained models, builds the
  // agent, binds the snapshot sockets, restores the checkpoint with options.resume, publishes
  // the current version and writes the endpoint file. Errors: InvalidArgument (config, bind),
  // NotFound (pretrained models, or no checkpoint to resume), FailedPrecondition (the
  // checkpoint was written under another config fingerprint), DataLoss (corrupt checkpoint).
  static StatusOr<std::unique_ptr<LearnerDaemon>> Create(proto::ServiceConfig config,
                                                         const LearnerDaemonOptions& options = {});

  // Trains until train.env_steps or *stop. At the budget: a final snapshot, a checkpoint and
  // agent.spirlts; on stop: a checkpoint. Serves snapshot requests throughout, also while
  // waiting for the replay. Errors: FailedPrecondition when the replay refuses the learner,
  // Internal for a non-finite loss, DataLoss after 100 bad replay replies in a row, I/O errors.
  StatusOr<LearnerRunResult> Run(const std::atomic<bool>* stop = nullptr);

  Status SaveCheckpoint();

  const proto::ServiceConfig& config() const { return config_; }
  const proto::EnvSpec& env_spec() const { return env_spec_; }
  int64_t updates() const { return updates_; }
  int64_t env_steps() const { return env_steps_; }
  uint64_t version() const { return version_; }
  // The counters a checkpoint stores now, by name (with the agent's optimiser step counts).
  std::map<std::string, int64_t> CounterValues();
  SacAgent& agent() { return *agent_; }
  ParameterPublisher& publisher() { return *publisher_; }
  const std::string& params_endpoint() const { return publisher_->params_endpoint(); }
  const std::string& snapshot_endpoint() const { return publisher_->snapshot_endpoint(); }
  std::string RunPath(const std::string& file) const {
    return config_.train().run().run_dir() + "/" + file;
  }

 private:
  LearnerDaemon(proto::ServiceConfig config, const LearnerDaemonOptions& options);
  Status LoadCheckpoint();
  // The checkpoint's counters by name, pointing at this daemon's members and the agent's
  // optimisers; has_offset_ (as 0 or 1) and version_ at the two given.
  std::vector<io::NamedCounter> CheckpointCounters(int64_t* has_offset, int64_t* version);
  Status SaveAgent();
  Status PublishNext();

  proto::ServiceConfig config_;
  LearnerDaemonOptions options_;
  std::string fingerprint_;
  nn::Rng root_;
  PretrainedModels models_;
  std::unique_ptr<SacAgent> agent_;
  proto::EnvSpec env_spec_;
  std::unique_ptr<net::ZapAuthenticator> authenticator_;  // CURVE allow-list (security.server_key)
  std::unique_ptr<ParameterPublisher> publisher_;
  std::unique_ptr<ReplaySampler> sampler_;
  // Counters (checkpointed); every random stream derives from updates_.
  int64_t updates_ = 0;
  int64_t env_steps_ = 0;        // after warm-up
  int64_t env_step_offset_ = 0;  // replay inserted_env_steps at the first update
  bool has_offset_ = false;
  uint64_t version_ = 0;  // last published snapshot version
  int64_t published_at_updates_ = -1;
  int64_t checkpointed_at_updates_ = -1;  // the newest checkpoint's updates and version
  uint64_t checkpointed_version_ = 0;
};

}  // namespace spirl::learner
