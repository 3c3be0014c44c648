#pragma once
// ReplayWriter: the actor's side of "Actor -> replay" (docs/protocol.md) over one DEALER
// socket whose routing id is the client id.
//   Enqueue(batch) -> pending queue (numbered, bounded) -> sent within the credit window
//     -> cumulative InsertAck -> resend window (bounded) -> forgotten
// Handshake on every connection (Hello; a refusal is a sticky FailedPrecondition that the
// daemon exits with). When a reply is owed for longer than the reply timeout, the writer
// sends a StatsRequest probe: a Stats answer from the same server_instance means the acks
// are only slow (the replay's rate limiter holds them) and it keeps waiting; a new
// server_instance, no answer within another timeout (the timeout then doubles up to
// max_reply_timeout, and the writer reconnects with a fresh socket), or an Error ("hello
// first" after a server restart, "expected sequence N") makes it redo the handshake; it then
// resends every batch it holds after the new last_sequence, renumbered consecutively from
// last_sequence + 1 so the server sees no gap, and counts what a restarted server lost that the
// resend window no longer held. Threading: not thread-safe; one thread (the actor loop) calls every
// method. Nothing runs in the background: the socket is only served inside Connect, Pump and Flush.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "common/net/socket.h"
#include "common/status.h"
#include "proto/service.pb.h"

namespace spirl::actor {

struct ReplayWriterOptions {
  std::string endpoint;   // the replay's ROUTER
  std::string client_id;  // "actor-0"; also the DEALER routing id
  proto::Role role = proto::ACTOR;
  proto::EnvSpec env;
  std::string config_fingerprint;           // config::ConfigFingerprint
  uint32_t max_pending_batches = 256;       // unacknowledged batches held (enqueued + in flight)
  uint32_t resend_window = 1024;            // acknowledged batches kept for a restarted replay
  uint32_t nominal_batch_transitions = 32;  // to estimate losses of batches no longer held
  // No reply for this long while waiting for one -> reconnect; doubles on every consecutive
  // timeout up to max_reply_timeout, back to reply_timeout after any reply.
  std::chrono::milliseconds reply_timeout{2000};
  std::chrono::milliseconds max_reply_timeout{16000};
  zmq::context_t* context = nullptr;  // nullptr = net::DefaultContext()
  net::SocketOptions
      curve;  // CURVE keys (net::ApplyClientSecurity / ApplyServerSecurity); none by default
};

// Counters for logs and tests.
struct ReplayWriterStats {
  uint64_t enqueued_batches = 0;
  uint64_t sent_batches = 0;  // including resends
  uint64_t resent_batches = 0;
  uint64_t acked_sequence = 0;    // cumulative ack (server's view after a handshake)
  uint64_t handshakes = 0;        // accepted ones
  uint64_t reconnects = 0;        // timeouts, errors and server restarts
  uint64_t slow_ack_probes = 0;   // timeouts answered by a live replay (rate-limited acks)
  uint64_t lost_batches = 0;      // acknowledged, then lost by a restarted replay
  uint64_t lost_transitions = 0;  // ... their transitions (lost_batches x nominal size)
  uint32_t credits = 0;
  std::string server_instance;
};

class ReplayWriter {
 public:
  // Creates the socket and connects (ZeroMQ connects in the background); sends nothing yet.
  // Errors: InvalidArgument for an empty client id or a malformed endpoint.
  static StatusOr<std::unique_ptr<ReplayWriter>> Create(ReplayWriterOptions options);

  // Sends Hello and waits up to `timeout` for the reply. Errors: FailedPrecondition with the
  // server's reason when refused; DeadlineExceeded-style Unavailable when nothing answered
  // (call again to keep waiting). Must succeed once before Enqueue.
  Status Connect(std::chrono::milliseconds timeout);
  bool connected() const { return state_ == State::kReady; }

  // Room for another batch? False means backpressure: stop stepping, keep calling Pump.
  // Connected, the writer holds at most two credit windows (one in flight, one queued), so a
  // replay whose rate limiter holds acks back pauses the environments at once and the data
  // stay fresh; while the replay is away it keeps producing up to max_pending_batches.
  bool CanEnqueue() const {
    const size_t connected_limit = 2 * static_cast<size_t>(std::max<uint32_t>(stats_.credits, 1));
    const size_t limit = state_ == State::kReady
                             ? std::min<size_t>(options_.max_pending_batches, connected_limit)
                             : options_.max_pending_batches;
    return pending_.size() < limit;
  }
  // Numbers the batch (client_id, sequence) and queues it. Errors: ResourceExhausted when the
  // pending queue is full; FailedPrecondition before the first accepted handshake.
  Status Enqueue(proto::InsertBatch batch);

  // Serves the socket: waits up to `timeout` for a reply when one is owed (returns at once
  // otherwise, after sending), handles every reply that arrived, sends what the credit window
  // allows and reconnects on timeouts. Errors (fatal, sticky): FailedPrecondition when a
  // handshake is refused, Internal when the replay rejects a batch as malformed.
  Status Pump(std::chrono::milliseconds timeout);
  // Pumps until every enqueued batch is acknowledged or `timeout` passes (Unavailable).
  Status Flush(std::chrono::milliseconds timeout);

  // Batches enqueued and not yet acknowledged; of those, sent and unacknowledged.
  size_t pending() const { return pending_.size(); }
  uint64_t in_flight() const { return sent_through_ - stats_.acked_sequence; }
  // The sequence the next Enqueue gets (0 before the first handshake).
  uint64_t next_sequence() const { return next_sequence_; }
  size_t held_acked() const { return acked_.size(); }
  const ReplayWriterStats& stats() const { return stats_; }

 private:
  enum class State { kIdle, kHandshaking, kReady, kRefused, kFailed };
  using Clock = std::chrono::steady_clock;
  struct Held {
    proto::Message message;  // body: insert
    uint64_t sequence() const { return message.insert().sequence(); }
    uint32_t count() const { return message.insert().count(); }
  };

  explicit ReplayWriter(ReplayWriterOptions options) : options_(std::move(options)) {}
  Status OpenSocket();
  Status StartHandshake(bool new_socket);
  void HandleReply(const net::Received& received);
  void HandleHelloReply(const proto::HelloReply& reply);
  void HandleAck(const proto::InsertAck& ack);
  void SendWithinCredits();
  void CheckTimeout();
  void MarkAckedThrough(uint64_t sequence);

  ReplayWriterOptions options_;
  std::unique_ptr<net::Socket> socket_;
  State state_ = State::kIdle;
  Status fatal_;
  bool ever_accepted_ = false;
  bool probe_sent_ = false;  // a StatsRequest asks whether a silent replay is alive
  uint64_t next_sequence_ = 0;
  uint64_t sent_through_ = 0;  // highest sequence sent on this connection
  std::deque<Held> pending_;   // unacknowledged, ascending consecutive sequences
  std::deque<Held> acked_;     // acknowledged, newest resend_window of them
  std::optional<Clock::time_point> waiting_since_;  // a reply is owed since then
  std::chrono::milliseconds current_timeout_{0};
  ReplayWriterStats stats_;
};

}  // namespace spirl::actor
