#include "actor/service/replay_writer.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "common/net/protocol.h"
#include "common/net/socket_security.h"

namespace spirl::actor {

StatusOr<std::unique_ptr<ReplayWriter>> ReplayWriter::Create(ReplayWriterOptions options) {
  if (options.client_id.empty()) return InvalidArgumentError("ReplayWriter needs a client id");
  if (options.endpoint.empty())
    return InvalidArgumentError("ReplayWriter needs the replay endpoint");
  if (options.max_pending_batches == 0)
    return InvalidArgumentError("max_pending_batches must be >= 1");
  auto writer = std::unique_ptr<ReplayWriter>(new ReplayWriter(std::move(options)));
  writer->current_timeout_ = writer->options_.reply_timeout;
  SPIRL_RETURN_IF_ERROR(writer->OpenSocket());
  return writer;
}

Status ReplayWriter::OpenSocket() {
  net::SocketOptions so;
  so.identity = options_.client_id;
  net::CopyCurve(options_.curve, &so);
  socket_ = std::make_unique<net::Socket>(zmq::socket_type::dealer, so, options_.context);
  return socket_->Connect(options_.endpoint);
}

Status ReplayWriter::StartHandshake(bool new_socket) {
  if (new_socket) {
    // A fresh socket drops whatever the old connection still had queued, so the new
    // connection starts with the Hello.
    SPIRL_RETURN_IF_ERROR(OpenSocket());
  }
  state_ = State::kHandshaking;
  sent_through_ = stats_.acked_sequence;  // nothing is in flight on the new handshake
  waiting_since_ = Clock::now();
  Status s = socket_->Send(
      net::MakeHello(options_.role, options_.client_id, options_.env, options_.config_fingerprint));
  if (!s.ok())
    spdlog::warn("{}: cannot send hello to {}: {}", options_.client_id, options_.endpoint,
                 s.ToString());
  return OkStatus();
}

Status ReplayWriter::Connect(std::chrono::milliseconds timeout) {
  if (state_ == State::kRefused || state_ == State::kFailed) return fatal_;
  if (state_ == State::kReady) return OkStatus();
  if (state_ == State::kIdle) SPIRL_RETURN_IF_ERROR(StartHandshake(/*new_socket=*/false));
  const auto deadline = Clock::now() + timeout;
  while (state_ == State::kHandshaking) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) break;
    SPIRL_RETURN_IF_ERROR(Pump(left));
  }
  if (state_ == State::kReady) return OkStatus();
  if (state_ == State::kRefused || state_ == State::kFailed) return fatal_;
  return UnavailableError("no handshake reply from the replay at " + options_.endpoint + " yet");
}

Status ReplayWriter::Enqueue(proto::InsertBatch batch) {
  if (state_ == State::kRefused || state_ == State::kFailed) return fatal_;
  if (!ever_accepted_)
    return FailedPreconditionError("ReplayWriter::Enqueue before the first accepted handshake");
  if (!CanEnqueue()) {
    return ResourceExhaustedError("pending queue full (" +
                                  std::to_string(options_.max_pending_batches) + " batches)");
  }
  Held held;
  proto::InsertBatch* insert = held.message.mutable_insert();
  *insert = std::move(batch);
  insert->set_client_id(options_.client_id);
  insert->set_sequence(next_sequence_++);
  pending_.push_back(std::move(held));
  ++stats_.enqueued_batches;
  if (state_ == State::kReady) SendWithinCredits();
  return OkStatus();
}

void ReplayWriter::SendWithinCredits() {
  if (state_ != State::kReady) return;
  const uint64_t acked = stats_.acked_sequence;
  while (sent_through_ - acked < stats_.credits && sent_through_ - acked < pending_.size()) {
    const Held& next = pending_[sent_through_ - acked];
    SPIRL_CHECK(next.sequence() == sent_through_ + 1, "pending batches must be consecutive");
    Status s = socket_->Send(next.message);
    if (!s.ok()) return;  // the socket's queue is full; try again on the next Pump
    if (!waiting_since_) waiting_since_ = Clock::now();
    ++sent_through_;
    ++stats_.sent_batches;
  }
}

void ReplayWriter::MarkAckedThrough(uint64_t sequence) {
  while (!pending_.empty() && pending_.front().sequence() <= sequence) {
    acked_.push_back(std::move(pending_.front()));
    pending_.pop_front();
  }
  while (acked_.size() > options_.resend_window) acked_.pop_front();
  stats_.acked_sequence = std::max(stats_.acked_sequence, sequence);
  sent_through_ = std::max(sent_through_, stats_.acked_sequence);
}

void ReplayWriter::HandleHelloReply(const proto::HelloReply& reply) {
  if (state_ != State::kHandshaking) return;  // a late duplicate
  if (!reply.accepted()) {
    state_ = State::kRefused;
    fatal_ = FailedPreconditionError("the replay at " + options_.endpoint + " refused " +
                                     options_.client_id + ": " + reply.reason());
    spdlog::error("{}", fatal_.message());
    return;
  }
  const uint64_t last = reply.last_sequence();
  if (!stats_.server_instance.empty() && reply.server_instance() != stats_.server_instance) {
    spdlog::warn("{}: the replay restarted (instance {} -> {}); it holds through sequence {}",
                 options_.client_id, stats_.server_instance, reply.server_instance(), last);
  }
  stats_.server_instance = reply.server_instance();
  stats_.credits = std::max<uint32_t>(1, reply.credits());
  ++stats_.handshakes;
  if (!ever_accepted_) {
    ever_accepted_ = true;
    next_sequence_ = last + 1;
    stats_.acked_sequence = last;
    sent_through_ = last;
    state_ = State::kReady;
    waiting_since_.reset();
    spdlog::info("{}: connected to the replay at {} (instance {}), sequences continue at {}",
                 options_.client_id, options_.endpoint, stats_.server_instance, next_sequence_);
    return;
  }
  // Everything held, oldest first: what the server has (<= last) stays acknowledged, the
  // rest is resent, renumbered from last + 1 so that batches the server lost and we no
  // longer hold leave no gap.
  std::deque<Held> all = std::move(acked_);
  for (Held& h : pending_) all.push_back(std::move(h));
  acked_.clear();
  pending_.clear();
  uint64_t first_unsent_old = next_sequence_;
  for (Held& h : all) {
    if (h.sequence() <= last) {
      acked_.push_back(std::move(h));
    } else {
      if (pending_.empty()) first_unsent_old = h.sequence();
      pending_.push_back(std::move(h));
    }
  }
  while (acked_.size() > options_.resend_window) acked_.pop_front();
  if (first_unsent_old > last + 1) {
    const uint64_t lost = first_unsent_old - (last + 1);
    stats_.lost_batches += lost;
    stats_.lost_transitions += lost * options_.nominal_batch_transitions;
    spdlog::warn(
        "{}: the replay lost {} acknowledged batches (about {} transitions) older than the resend "
        "window",
        options_.client_id, lost, lost * options_.nominal_batch_transitions);
  }
  uint64_t sequence = last;
  for (Held& h : pending_) h.message.mutable_insert()->set_sequence(++sequence);
  next_sequence_ = sequence + 1;
  stats_.acked_sequence = last;
  sent_through_ = last;
  state_ = State::kReady;
  waiting_since_.reset();
  const uint64_t before = stats_.sent_batches;
  SendWithinCredits();
  stats_.resent_batches += std::min<uint64_t>(stats_.sent_batches - before, pending_.size());
  if (!pending_.empty()) {
    spdlog::info("{}: re-handshake accepted (replay holds through {}), resending {} batches",
                 options_.client_id, last, pending_.size());
  }
}

void ReplayWriter::HandleAck(const proto::InsertAck& ack) {
  if (state_ != State::kReady) return;  // answers to the previous connection's sends
  if (ack.sequence() > sent_through_) {
    spdlog::warn("{}: ack for sequence {} beyond what was sent ({}); ignored", options_.client_id,
                 ack.sequence(), sent_through_);
    return;
  }
  if (ack.credits() > 0) stats_.credits = ack.credits();
  MarkAckedThrough(ack.sequence());
}

void ReplayWriter::HandleReply(const net::Received& received) {
  current_timeout_ = options_.reply_timeout;
  probe_sent_ = false;
  if (!received.status.ok()) {
    spdlog::warn("{}: unreadable reply from the replay: {}", options_.client_id,
                 received.status.ToString());
    return;
  }
  const proto::Message& m = received.message;
  switch (m.body_case()) {
    case proto::Message::kHelloReply:
      HandleHelloReply(m.hello_reply());
      break;
    case proto::Message::kInsertAck:
      HandleAck(m.insert_ack());
      break;
    case proto::Message::kStats:
      // The answer to a probe: alive (acks are only slow) unless it is another instance.
      if (state_ == State::kReady && m.stats().server_instance() != stats_.server_instance) {
        spdlog::warn("{}: the replay restarted (instance {} -> {}); redoing the handshake",
                     options_.client_id, stats_.server_instance, m.stats().server_instance());
        ++stats_.reconnects;
        (void)StartHandshake(/*new_socket=*/false);
      } else {
        ++stats_.slow_ack_probes;
      }
      break;
    case proto::Message::kError: {
      if (state_ != State::kReady) break;  // answers to sends from before the handshake
      const std::string& reason = m.error().reason();
      const std::string& code = m.error().code();
      if (code == "no_hello" || code == "sequence_gap" || net::IsTransientErrorCode(code) ||
          reason.find("hello first") != std::string::npos ||
          reason.find("expected sequence") != std::string::npos) {
        // Not stored (refused for load, or out of step): the handshake's last_sequence says
        // where to resend from.
        spdlog::warn("{}: replay says \"{}\"{}; redoing the handshake", options_.client_id, reason,
                     code.empty() ? "" : " (" + code + ")");
        ++stats_.reconnects;
        (void)StartHandshake(/*new_socket=*/false);
      } else {
        state_ = State::kFailed;
        fatal_ =
            InternalError("the replay rejected a batch from " + options_.client_id + ": " + reason);
        spdlog::error("{}", fatal_.message());
      }
      break;
    }
    default:
      spdlog::warn("{}: unexpected {} from the replay; ignored", options_.client_id,
                   net::BodyName(m));
  }
  if (state_ == State::kReady) {
    if (in_flight() == 0) {
      waiting_since_.reset();
    } else {
      waiting_since_ = Clock::now();
    }
  }
}

void ReplayWriter::CheckTimeout() {
  if (!waiting_since_ || state_ == State::kRefused || state_ == State::kFailed) return;
  if (Clock::now() - *waiting_since_ < current_timeout_) return;
  if (state_ == State::kReady && !probe_sent_) {
    // Acks may be late on purpose (the replay's rate limiter holds them while the learner
    // catches up): ask for Stats, which the replay answers at once, before giving up on it.
    proto::Message probe;
    probe.mutable_stats_request();
    if (socket_->Send(probe).ok()) {
      probe_sent_ = true;
      waiting_since_ = Clock::now();
      return;
    }
  }
  spdlog::warn("{}: no reply from the replay at {} for {} ms; reconnecting", options_.client_id,
               options_.endpoint, current_timeout_.count());
  probe_sent_ = false;
  ++stats_.reconnects;
  current_timeout_ = std::min(2 * current_timeout_, options_.max_reply_timeout);
  Status s = StartHandshake(/*new_socket=*/true);
  if (!s.ok()) spdlog::warn("{}: reconnect failed: {}", options_.client_id, s.ToString());
}

Status ReplayWriter::Pump(std::chrono::milliseconds timeout) {
  if (state_ == State::kRefused || state_ == State::kFailed) return fatal_;
  if (state_ == State::kIdle) return OkStatus();
  SendWithinCredits();
  std::chrono::milliseconds wait{0};
  if (waiting_since_) {
    const auto until_timeout = std::chrono::duration_cast<std::chrono::milliseconds>(
        *waiting_since_ + current_timeout_ - Clock::now());
    wait = std::clamp(until_timeout, std::chrono::milliseconds(0), timeout);
  }
  try {
    for (std::optional<net::Received> r = socket_->Receive(wait); r;
         r = socket_->Receive(std::chrono::milliseconds(0))) {
      HandleReply(*r);
      if (state_ == State::kRefused || state_ == State::kFailed) return fatal_;
    }
  } catch (const zmq::error_t& e) {
    if (e.num() != EINTR) throw;  // a signal interrupted the wait: the caller checks its stop flag
  }
  CheckTimeout();
  SendWithinCredits();
  return OkStatus();
}

Status ReplayWriter::Flush(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!pending_.empty()) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) {
      return UnavailableError(std::to_string(pending_.size()) +
                              " batches still unacknowledged by the replay");
    }
    SPIRL_RETURN_IF_ERROR(Pump(std::min(left, std::chrono::milliseconds(50))));
  }
  return OkStatus();
}

}  // namespace spirl::actor
