#pragma once
// ReplayServer: the replay daemon of docs/protocol.md. One ROUTER socket serves actors
// (Hello, InsertBatch -> InsertAck), learners (SampleRequest -> SampleBatch, pipelined, in
// request order) and anyone asking for Stats, in front of one replay::Table whose rate
// limiter keeps samples per insert fixed.
// Data flow: ROUTER -> I/O thread (parse, handshake, sessions) -> insert queue -> insert
// worker (validate, sequence, encode, Table::InsertBatch) / sample queue -> sampler worker
// (Table::Sample, decode) -> inproc PUSH -> I/O thread -> ROUTER. The insert worker also
// takes checkpoints (table snapshot + sequences + counters at one batch boundary) and hands
// them to the checkpoint thread, which writes <run_dir>/replay/checkpoint.spirlrb atomically
// while serving goes on.
// Durability: with replay.durable_acks (default) every stored batch is appended to the
// insert log (insert_log.h) and acknowledged only after the log's fsync, one sync for all
// the batches stored since the last (group commit); a restart restores the checkpoint and
// replays the log segments after it, so a kill at any moment loses no acknowledged batch.
// Limits: the bytes of everything queued or in flight are bounded by replay.max_queued_bytes
// (ByteBudget), each session's inserts by its credit window and its sample requests by
// replay.max_pending_samples; the I/O thread refuses beyond them at once, and refuses bad
// shapes and non-finite values itself, so a client the rate limiter holds delays no other
// client's stats or refusals. Roles: actors insert, learners sample, anyone asks for stats;
// under CURVE a key may take only the roles its allow-list entry grants (net::ClientRoles).
// Threading: Create/Start/Stop from one controlling thread; GetStats from any thread. The
// object owns its four threads and joins them in Stop() (called by the destructor).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "common/net/client_roles.h"
#include "common/net/socket.h"
#include "common/net/zap_authenticator.h"
#include "common/status.h"
#include "common/sync/mutex.h"
#include "proto/service.pb.h"
#include "replay/server/bounded_queue.h"
#include "replay/server/byte_budget.h"
#include "replay/server/insert_log.h"
#include "replay/server/replay_checkpoint.h"
#include "replay/table/table.h"

namespace spirl::replay {

struct ReplayServerOptions {
  std::string run_dir;                // overrides train.run.run_dir (checkpoint location)
  std::string bind;                   // overrides replay.bind
  zmq::context_t* context = nullptr;  // nullptr = net::DefaultContext() (inproc:// peers share it)
  bool checkpoints = true;            // false: never read or write a checkpoint (benchmarks)
  std::chrono::milliseconds stats_interval{10000};  // stats log line and rate window
  uint64_t seed = 0;                    // the sampler's random stream; 0 = random per start
  size_t insert_queue_batches = 1024;   // insert batches waiting for the insert worker
  size_t sample_queue_requests = 1024;  // sample requests waiting for the sampler worker
  // A session (a connection's accepted hello) with no message for this long is forgotten;
  // the client's next insert or sample request is answered "hello first" and it redoes the
  // handshake. Keeps the session table bounded when clients reconnect often. 0 = never.
  std::chrono::milliseconds session_idle_timeout{std::chrono::minutes(5)};
  // Overrides replay.max_queued_bytes (0 = the config's, or its machine-sized default).
  int64_t max_queued_bytes = 0;
};

// replay.max_queued_bytes when set, else 1/16 of physical memory within 64 MiB .. 2 GiB.
int64_t DefaultMaxQueuedBytes();

class ReplayServer {
 public:
  // Builds the table from a validated config (config::ValidateServiceConfig) and restores
  // <run_dir>/replay/checkpoint.spirlrb when it exists. Errors: InvalidArgument for a table
  // the config cannot describe; DataLoss naming the file for a corrupt or truncated
  // checkpoint (never silently starts empty); a checkpoint the table refuses (e.g. more items
  // than the capacity) as InvalidArgument naming the file.
  static StatusOr<std::unique_ptr<ReplayServer>> Create(proto::ServiceConfig config,
                                                        ReplayServerOptions options = {});
  ~ReplayServer();
  ReplayServer(const ReplayServer&) = delete;
  ReplayServer& operator=(const ReplayServer&) = delete;

  // Errors also: FailedPrecondition naming both specs when replay.env_spec pins a spec other
  // than the one the checkpoint holds; DataLoss naming the segment and byte for an insert
  // log corrupt before its newest segment's tail.
  // Binds the ROUTER (options.bind or replay.bind; "tcp://127.0.0.1:*" picks a port) and
  // starts the threads. Returns the bound endpoint. Errors: the bind's; FailedPrecondition
  // when called twice.
  StatusOr<std::string> Start();

  // Stops serving: unblocks and joins the workers (an insert batch cut short is not acked,
  // and is left out of the checkpoint so its resend is stored; inserts and sample requests
  // arriving meanwhile are dropped unanswered, so clients resend to the next instance), writes
  // the final checkpoint, then joins the I/O thread. Returns the final checkpoint's status.
  // Idempotent.
  Status Stop();

  // The counters a StatsRequest returns.
  proto::Stats GetStats() const;

  // Sessions held now, and forgotten for idleness since Start (any thread).
  uint64_t open_sessions() const { return open_sessions_.load(); }
  uint64_t expired_sessions() const { return expired_sessions_.load(); }

  const std::string& server_instance() const { return instance_; }
  const std::string& endpoint() const { return endpoint_; }
  const std::string& checkpoint_path() const { return checkpoint_path_; }
  const std::string& config_fingerprint() const { return fingerprint_; }
  // The spec replay.env_spec pinned, or (unpinned) the one the first actor or learner or the
  // checkpoint fixed, if any.
  std::optional<proto::EnvSpec> env_spec() const;
  int64_t max_queued_bytes() const { return insert_budget_.limit() + sample_budget_.limit(); }

 private:
  // A message a worker handles. `bytes` and `slot` hold its share of the byte budget and of
  // its session's window until it is answered (released just before the reply is sent).
  struct Request {
    std::string identity;
    std::string client_id;
    proto::Message message;
    ByteBudget::Reservation bytes;
    RequestSlots::Slot slot;
    RequestSlots::Slot client_slot;  // counts the client_id's inserts until answered
  };
  // A reply the insert worker holds until the insert log's next sync.
  struct HeldReply {
    std::string identity;
    proto::Message message;
    ByteBudget::Reservation bytes;
    RequestSlots::Slot slot;
    RequestSlots::Slot client_slot;
  };
  // An actor's hello answered only once none of its client_id's inserts is still queued,
  // being stored or waiting for the log's sync: its last_sequence is then what is on disk,
  // and a restarted actor does not reuse sequences its predecessor's queued batches take.
  struct DeferredHello {
    std::string identity;
    std::string client_id;
  };
  struct Session {
    std::string client_id;
    proto::Role role = proto::ROLE_UNKNOWN;
    Clock::time_point last_seen;  // the connection's newest message
    RequestSlots inserts{1};      // the credit window
    RequestSlots samples{1};      // replay.max_pending_samples
  };

  ReplayServer(proto::ServiceConfig config, ReplayServerOptions options);
  Status RestoreCheckpoint();
  std::string LogDir() const;

  // I/O thread.
  void IoLoop();
  void ReceiveBurst();
  void HandleMessage(net::Received& received, ByteBudget::Reservation bytes);
  void HandleHello(const std::string& identity, const std::string& user_id,
                   const proto::Hello& hello);
  void AnswerHello(const std::string& identity, const std::string& client_id);
  void AnswerDeferredHellos();
  void RefuseRequest(const std::string& identity, const proto::Message& message,
                     const std::string& code, const std::string& reason);
  void MaybeTrimMemory(Clock::time_point now);
  void ForwardReplies();
  void SendToClient(const std::string& identity, const proto::Message& message);
  void RejectToClient(const std::string& identity, const std::string& code,
                      const std::string& message, uint64_t sequence = 0, uint64_t request_id = 0);
  void LogStats(Clock::time_point now);
  void ExpireIdleSessions(Clock::time_point now);

  // Insert worker.
  void InsertLoop();
  void HandleInsert(Request& request);
  void Hold(Request& request, proto::Message reply);
  void CommitHeldReplies();
  void WaitCommitterIdle();
  bool CommitterIdle() const;
  Status LogError() const;
  // An ack of a stored batch becomes an "internal" Error once the log failed (not durable).
  static void RefuseUndurableAck(const Status& log_error, HeldReply* held);

  // Committer thread.
  void CommitLoop();
  void MaybeCheckpoint(bool force);
  ReplayCheckpoint TakeCheckpoint() const;

  // Sampler worker.
  void SampleLoop();
  void HandleSample(Request& request);

  // Checkpoint thread.
  void CheckpointLoop();
  Status WriteCheckpoint(const ReplayCheckpoint& checkpoint);

  // Any thread.
  void CountRejected(const std::string& reason, const std::string& message);
  static void SendReply(net::Socket& push, const std::string& identity,
                        const proto::Message& message);

  const proto::ServiceConfig config_;
  const ReplayServerOptions options_;
  const std::string fingerprint_;
  const std::string instance_;
  const std::string checkpoint_path_;
  const std::string replies_endpoint_;
  zmq::context_t* context_;
  std::unique_ptr<Table> table_;
  std::string endpoint_;
  const bool pinned_spec_;  // replay.env_spec set
  net::ClientRoles roles_;  // CURVE key -> roles (empty without CURVE)
  // The byte budget, split so that inserts waiting for samples can never take the room the
  // sample requests that release them need: 3/4 for inserts, 1/4 for sample requests and
  // their replies.
  ByteBudget insert_budget_;
  ByteBudget sample_budget_;
  int64_t sample_reply_bytes_per_item_ = 0;  // budget charged per sampled item

  std::unique_ptr<net::ZapAuthenticator> authenticator_;  // CURVE allow-list (security.server_key)
  std::unique_ptr<net::Socket> router_;                   // I/O thread
  std::unique_ptr<net::Socket> replies_;                  // I/O thread (PULL)
  std::unique_ptr<net::Socket> insert_push_;              // insert worker
  std::unique_ptr<net::Socket> sample_push_;              // sampler worker
  std::map<std::string, Session> sessions_;  // I/O thread: routing id -> accepted hello
  std::map<std::string, RequestSlots>
      client_inserts_;                          // I/O thread: client_id -> inserts in flight
  std::vector<DeferredHello> deferred_hellos_;  // I/O thread

  BoundedQueue<Request> insert_queue_;
  BoundedQueue<Request> sample_queue_;
  BoundedQueue<ReplayCheckpoint> checkpoint_queue_{1};

  // Insert worker only (read by Stop after the join).
  std::unique_ptr<InsertLog> log_;     // null without durable_acks or checkpoints
  Status log_error_;                   // sticky: the log failed, inserts are refused
  uint64_t restored_log_segment_ = 0;  // highest segment found at start
  std::vector<HeldReply> held_;        // replies of batches stored since the last commit

  // The committer thread syncs the insert log for groups of held replies and then sends
  // them, while the insert worker goes on storing the next batches (group commit, pipelined).
  // Guards the fields below (commit_cv_ signals work and idleness).
  mutable Mutex commit_mu_;
  std::condition_variable commit_cv_;
  // Written to the log, waiting for its sync.
  std::vector<HeldReply> commit_queue_ SPIRL_GUARDED_BY(commit_mu_);
  bool committing_ SPIRL_GUARDED_BY(commit_mu_) = false;  // a group is being synced
  bool stop_committer_ SPIRL_GUARDED_BY(commit_mu_) = false;
  // A failed sync: inserts are refused from then on.
  Status commit_error_ SPIRL_GUARDED_BY(commit_mu_);
  std::unique_ptr<net::Socket> commit_push_;  // committer thread
  std::vector<Key> pending_keys_;             // keys of the batch being stored (not yet acked)
  Clock::time_point next_checkpoint_;
  int64_t checkpointed_inserts_ = -1, checkpointed_samples_ = -1;
  double max_priority_ = 1.0;

  // Guards the fields below: written by the I/O thread and the insert worker.
  mutable Mutex state_mu_;
  std::optional<proto::EnvSpec> env_ SPIRL_GUARDED_BY(state_mu_);
  // Written by the insert worker only.
  std::map<std::string, uint64_t> last_sequence_ SPIRL_GUARDED_BY(state_mu_);
  std::set<std::string> clients_ SPIRL_GUARDED_BY(state_mu_);
  std::map<std::string, uint64_t> rejected_ SPIRL_GUARDED_BY(state_mu_);
  double staleness_sum_ SPIRL_GUARDED_BY(state_mu_) = 0.0;
  uint64_t staleness_count_ SPIRL_GUARDED_BY(state_mu_) = 0;
  double inserts_per_s_ SPIRL_GUARDED_BY(state_mu_) = 0.0;
  double samples_per_s_ SPIRL_GUARDED_BY(state_mu_) = 0.0;

  std::atomic<uint64_t> inserted_transitions_{0};  // written by the insert worker
  std::atomic<uint64_t> inserted_env_steps_{0};
  std::atomic<uint64_t> newest_policy_version_{
      0};  // written by the insert worker (since this start)
  std::atomic<uint64_t> duplicates_dropped_{0};
  std::atomic<uint64_t> sampled_transitions_{0};  // written by the sampler worker
  std::atomic<uint64_t> checkpoints_{0};          // written by whoever writes checkpoints
  std::atomic<uint64_t> last_checkpoint_inserts_{0};
  std::atomic<uint64_t> open_sessions_{0};  // written by the I/O thread
  std::atomic<uint64_t> expired_sessions_{0};
  std::atomic<uint64_t> log_syncs_{0};  // written by the insert worker
  std::atomic<uint64_t> log_sync_micros_{0};
  std::atomic<uint64_t> log_replayed_batches_{0};  // at start
  Clock::time_point last_trim_;                    // I/O thread
  int64_t large_bytes_since_trim_ = 0;             // I/O thread: large messages received

  std::atomic<bool> stop_workers_{false};
  std::atomic<bool> stop_io_{false};
  bool started_ = false;
  bool stopped_ = false;
  Status stop_status_;
  std::thread io_thread_, insert_thread_, sample_thread_, checkpoint_thread_, commit_thread_;
};

}  // namespace spirl::replay
