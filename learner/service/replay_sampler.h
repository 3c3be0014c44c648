#pragma once
// ReplaySampler: the learner's side of "Learner <- replay" (docs/protocol.md) over one DEALER
// socket:
//   Hello(LEARNER) -> HelloReply -> keep `prefetch` SampleRequests in flight
//     -> SampleBatch (validated, decoded to features x batch matrices) -> Next()
// Replies are matched to outstanding request ids; a refused Hello is a FailedPrecondition
// naming the server's reason. On "hello first" from the server, a HelloReply with a new
// server_instance, or `silence` without any reply while requests are outstanding, it redoes
// the handshake and re-sends its outstanding requests (same ids; a late duplicate reply is
// dropped). A replay that is only waiting (warm-up, rate limiter) answers the same instance;
// the silence window then doubles (up to max_silence) until a batch arrives, so waiting
// costs few duplicate samples while a restart is still noticed within `silence`. A malformed
// or mis-shaped reply makes Next return InvalidArgument naming what was wrong; the request is
// replaced, so the next call goes on.
// Threading: one thread at a time (it owns a ZeroMQ socket).

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "common/net/socket.h"
#include "common/status.h"
#include "proto/service.pb.h"
#include "replay/table/transition_ring.h"

namespace spirl::learner {

struct ReplaySamplerOptions {
  std::string endpoint;            // the replay's ROUTER, e.g. "tcp://127.0.0.1:7460"
  proto::EnvSpec env;              // what the data means; fixes the batch shapes
  std::string config_fingerprint;  // config::ConfigFingerprint of the service config
  std::string client_id = "learner";
  uint32_t batch_size = 256;
  uint32_t prefetch = 4;  // SampleRequests kept in flight
  // With requests outstanding and nothing heard for this long, re-handshake and re-send.
  std::chrono::milliseconds silence{std::chrono::seconds(5)};
  std::chrono::milliseconds max_silence{std::chrono::seconds(60)};
  std::chrono::milliseconds hello_resend{std::chrono::seconds(2)};  // unanswered Hello resent
  int64_t max_message_bytes = 64 << 20;
  zmq::context_t* context = nullptr;  // nullptr = net::DefaultContext()
  net::SocketOptions
      curve;  // CURVE keys (net::ApplyClientSecurity / ApplyServerSecurity); none by default
};

// One decoded SampleBatch.
struct SampledBatch {
  replay::TransitionBatch batch;         // obs / next_obs obs_dim x B, action action_dim x B, ...
  std::vector<uint64_t> policy_version;  // per item: the snapshot version that chose the action
  uint64_t request_id = 0;
  uint64_t table_size = 0;
  uint64_t inserted_transitions = 0;
  uint64_t inserted_env_steps = 0;  // low-level steps of every transition ever inserted
};

// Counters for logs and tests.
struct ReplaySamplerStats {
  uint64_t handshakes = 0;     // accepted HelloReplies
  uint64_t requests_sent = 0;  // SampleRequests sent, re-sends included
  uint64_t batches = 0;        // good batches returned
  uint64_t bad_replies = 0;    // replies refused by validation
  uint64_t stale_replies = 0;  // batches for no outstanding request (dropped)
  uint64_t reissues = 0;       // times outstanding requests were re-sent
};

class ReplaySampler {
 public:
  // Connects (in the background; nothing is awaited here). Errors: InvalidArgument for a bad
  // endpoint, a zero batch size, or an EnvSpec with a zero obs_dim / action_dim.
  static StatusOr<std::unique_ptr<ReplaySampler>> Connect(const ReplaySamplerOptions& options);

  // The next batch, in request order, waiting until `deadline`. `policy_version` goes into the
  // requests sent from now on (the replay's staleness statistics). Errors: DeadlineExceeded-
  // like Unavailable("no batch before the deadline") on timeout (call again), FailedPrecondition
  // when the replay refused the handshake (do not retry), InvalidArgument for a bad reply.
  StatusOr<SampledBatch> Next(std::chrono::steady_clock::time_point deadline,
                              uint64_t policy_version = 0);

  bool handshaken() const { return accepted_; }
  const std::string& server_instance() const { return server_instance_; }
  size_t outstanding() const { return outstanding_.size(); }
  const ReplaySamplerStats& stats() const { return stats_; }

 private:
  explicit ReplaySampler(ReplaySamplerOptions options);
  void SendHello();
  Status SendRequest(uint64_t id);
  void FillPipeline();
  void ReissueOutstanding();
  // Handles one received message; sets *out when it was a good batch.
  Status Handle(const net::Received& received, std::optional<SampledBatch>* out);
  Status Decode(const proto::SampleBatch& b, SampledBatch* out) const;

  ReplaySamplerOptions options_;
  net::Socket socket_;
  bool accepted_ = false;
  bool hello_pending_ = false;
  std::string server_instance_;
  Status refused_;
  uint64_t next_id_ = 1;
  uint64_t policy_version_ = 0;
  std::deque<uint64_t> outstanding_;  // request ids in send order
  std::chrono::steady_clock::time_point last_heard_, hello_sent_at_;
  std::chrono::milliseconds silence_;  // the current window (backs off while the replay waits)
  bool silence_hello_ = false;         // the pending Hello was sent because of silence
  ReplaySamplerStats stats_;
};

}  // namespace spirl::learner
