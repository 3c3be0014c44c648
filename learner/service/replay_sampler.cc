#include "learner/service/replay_sampler.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/net/protocol.h"
#include "common/net/socket_security.h"
#include "replay/server/transition_record.h"

namespace spirl::learner {
namespace {

using Clock = std::chrono::steady_clock;

net::SocketOptions DealerOptions(const ReplaySamplerOptions& o) {
  net::SocketOptions s;
  s.max_message_bytes = o.max_message_bytes;
  net::CopyCurve(o.curve, &s);
  return s;
}

// Copies `n` transition-major rows of `width` floats into a width x n column-major matrix.
Status DecodeMatrix(const google::protobuf::RepeatedField<float>& values, const char* field,
                    int width, int n, nn::Matrix* out) {
  const int64_t expected = static_cast<int64_t>(width) * n;
  if (values.size() != expected) {
    return InvalidArgumentError(std::string("sample batch field ") + field + " holds " +
                                std::to_string(values.size()) + " floats, expected count " +
                                std::to_string(n) + " x " + std::to_string(width) + " = " +
                                std::to_string(expected));
  }
  for (int i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return InvalidArgumentError(std::string("sample batch field ") + field +
                                  " has a non-finite value at item " +
                                  std::to_string(i / std::max(1, width)));
    }
  }
  out->resize(width, n);
  if (expected > 0)
    std::memcpy(out->data(), values.data(), sizeof(float) * static_cast<size_t>(expected));
  return OkStatus();
}

}  // namespace

ReplaySampler::ReplaySampler(ReplaySamplerOptions options)
    : options_(std::move(options)),
      socket_(zmq::socket_type::dealer, DealerOptions(options_), options_.context),
      silence_(options_.silence) {}

StatusOr<std::unique_ptr<ReplaySampler>> ReplaySampler::Connect(
    const ReplaySamplerOptions& options) {
  if (options.batch_size == 0)
    return InvalidArgumentError("replay sampler: batch_size must be positive");
  if (options.prefetch == 0)
    return InvalidArgumentError("replay sampler: prefetch must be positive");
  if (options.env.obs_dim() == 0 || options.env.action_dim() == 0) {
    return InvalidArgumentError("replay sampler: the EnvSpec needs obs_dim and action_dim");
  }
  auto sampler = std::unique_ptr<ReplaySampler>(new ReplaySampler(options));
  SPIRL_RETURN_IF_ERROR(sampler->socket_.Connect(options.endpoint));
  return sampler;
}

void ReplaySampler::SendHello() {
  accepted_ = false;
  hello_pending_ = true;
  hello_sent_at_ = Clock::now();
  Status s = socket_.Send(net::MakeHello(proto::LEARNER, options_.client_id, options_.env,
                                         options_.config_fingerprint));
  if (!s.ok()) spdlog::debug("replay sampler: hello not sent ({}); retrying", s.ToString());
}

Status ReplaySampler::SendRequest(uint64_t id) {
  proto::Message m;
  proto::SampleRequest* r = m.mutable_sample_request();
  r->set_request_id(id);
  r->set_batch_size(options_.batch_size);
  r->set_policy_version(policy_version_);
  ++stats_.requests_sent;
  return socket_.Send(m);
}

void ReplaySampler::FillPipeline() {
  while (accepted_ && outstanding_.size() < options_.prefetch) {
    const uint64_t id = next_id_++;
    outstanding_.push_back(id);
    // A failed send is recovered by the silence re-handshake, which re-sends every id.
    if (Status s = SendRequest(id); !s.ok())
      spdlog::debug("replay sampler: request {} not sent ({})", id, s.ToString());
  }
}

void ReplaySampler::ReissueOutstanding() {
  if (outstanding_.empty()) return;
  ++stats_.reissues;
  for (uint64_t id : outstanding_) (void)SendRequest(id);
}

Status ReplaySampler::Decode(const proto::SampleBatch& b, SampledBatch* out) const {
  const int n = static_cast<int>(b.count());
  if (b.count() != options_.batch_size) {
    return InvalidArgumentError("sample batch has count " + std::to_string(b.count()) +
                                ", requested " + std::to_string(options_.batch_size));
  }
  const int obs_dim = static_cast<int>(options_.env.obs_dim()),
            action_dim = static_cast<int>(options_.env.action_dim());
  replay::TransitionBatch& t = out->batch;
  SPIRL_RETURN_IF_ERROR(DecodeMatrix(b.obs(), "obs", obs_dim, n, &t.obs));
  SPIRL_RETURN_IF_ERROR(DecodeMatrix(b.action(), "action", action_dim, n, &t.action));
  SPIRL_RETURN_IF_ERROR(DecodeMatrix(b.reward(), "reward", 1, n, &t.reward));
  SPIRL_RETURN_IF_ERROR(DecodeMatrix(b.next_obs(), "next_obs", obs_dim, n, &t.next_obs));
  SPIRL_RETURN_IF_ERROR(DecodeMatrix(b.done(), "done", 1, n, &t.done));
  // n-step transitions carry their bootstrap discounts; one-step batches none (gamma).
  if (b.discount_size() == 0) {
    t.discount.resize(0, 0);
  } else {
    SPIRL_RETURN_IF_ERROR(DecodeMatrix(b.discount(), "discount", 1, n, &t.discount));
    for (int i = 0; i < n; ++i) {
      if (!replay::IsBootstrapDiscount(t.discount(0, i))) {
        return InvalidArgumentError("sample batch field discount has " +
                                    std::to_string(t.discount(0, i)) + " at item " +
                                    std::to_string(i) + ", not in (0, 1]");
      }
    }
  }
  if (b.policy_version_size() != n) {
    return InvalidArgumentError("sample batch field policy_version holds " +
                                std::to_string(b.policy_version_size()) +
                                " values, expected count " + std::to_string(n));
  }
  out->policy_version.assign(b.policy_version().begin(), b.policy_version().end());
  out->request_id = b.request_id();
  out->table_size = b.table_size();
  out->inserted_transitions = b.inserted_transitions();
  out->inserted_env_steps = b.inserted_env_steps();
  return OkStatus();
}

Status ReplaySampler::Handle(const net::Received& received, std::optional<SampledBatch>* out) {
  if (!received.status.ok()) {
    ++stats_.bad_replies;
    return InvalidArgumentError("replay sent a bad message: " + received.status.message());
  }
  const proto::Message& m = received.message;
  switch (m.body_case()) {
    case proto::Message::kHelloReply: {
      const proto::HelloReply& r = m.hello_reply();
      if (!r.accepted()) {
        refused_ = FailedPreconditionError("the replay at " + options_.endpoint +
                                           " refused the learner: " + r.reason());
        return refused_;
      }
      const bool restarted = !server_instance_.empty() && r.server_instance() != server_instance_;
      const bool redo = hello_pending_;
      if (restarted)
        spdlog::warn("replay restarted (instance {} -> {})", server_instance_, r.server_instance());
      if (silence_hello_ && !restarted)
        silence_ = std::min(2 * silence_, std::max(options_.silence, options_.max_silence));
      silence_hello_ = false;
      server_instance_ = r.server_instance();
      hello_pending_ = false;
      accepted_ = true;
      if (redo || restarted) {
        ++stats_.handshakes;
        ReissueOutstanding();
      }
      FillPipeline();
      return OkStatus();
    }
    case proto::Message::kSampleBatch: {
      const proto::SampleBatch& b = m.sample_batch();
      auto it = std::find(outstanding_.begin(), outstanding_.end(), b.request_id());
      if (it == outstanding_.end()) {
        ++stats_.stale_replies;  // a duplicate answer to a re-sent request
        return OkStatus();
      }
      outstanding_.erase(it);
      SampledBatch decoded;
      Status s = Decode(b, &decoded);
      FillPipeline();
      if (!s.ok()) {
        ++stats_.bad_replies;
        return s.WithContext("replay reply to request " + std::to_string(b.request_id()));
      }
      ++stats_.batches;
      silence_ = options_.silence;
      *out = std::move(decoded);
      return OkStatus();
    }
    case proto::Message::kError: {
      const proto::Error& e = m.error();
      const std::string& reason = e.reason();
      if (reason == "hello first" ||
          e.code() == "no_hello") {  // the server does not know this connection
        if (!hello_pending_) SendHello();
        return OkStatus();
      }
      auto it = std::find(outstanding_.begin(), outstanding_.end(), e.request_id());
      if (net::IsTransientErrorCode(e.code()) && it != outstanding_.end()) {
        // Refused for load, not for what it asked: ask again (the replay answers at once, so
        // this paces itself on the round trip).
        ++stats_.reissues;
        (void)SendRequest(*it);
        return OkStatus();
      }
      ++stats_.bad_replies;
      // The error names its request; an old server's does not, and answers the oldest.
      if (it != outstanding_.end()) {
        outstanding_.erase(it);
      } else if (!outstanding_.empty()) {
        outstanding_.pop_front();
      }
      FillPipeline();
      return InvalidArgumentError("the replay answered an error: " + reason);
    }
    default:
      ++stats_.bad_replies;
      return InvalidArgumentError("unexpected " + net::BodyName(m) + " message from the replay");
  }
}

StatusOr<SampledBatch> ReplaySampler::Next(Clock::time_point deadline, uint64_t policy_version) {
  policy_version_ = policy_version;
  if (!refused_.ok()) return refused_;
  if (!accepted_ && !hello_pending_) SendHello();
  while (true) {
    Clock::time_point now = Clock::now();
    if (accepted_ && !outstanding_.empty() && now - last_heard_ > silence_) {
      spdlog::warn("replay silent for {} ms with {} requests outstanding: handshaking again",
                   std::chrono::duration_cast<std::chrono::milliseconds>(now - last_heard_).count(),
                   outstanding_.size());
      last_heard_ = now;
      SendHello();
      silence_hello_ = true;
    }
    if (hello_pending_ && now - hello_sent_at_ > options_.hello_resend) SendHello();
    if (now >= deadline) return UnavailableError("no batch from the replay before the deadline");
    Clock::time_point wake = deadline;
    if (hello_pending_) wake = std::min(wake, hello_sent_at_ + options_.hello_resend);
    if (accepted_ && !outstanding_.empty()) wake = std::min(wake, last_heard_ + silence_);
    const auto wait = std::max(std::chrono::milliseconds(0),
                               std::chrono::ceil<std::chrono::milliseconds>(wake - now));
    std::optional<net::Received> r = socket_.Receive(wait);
    if (!r) continue;
    last_heard_ = Clock::now();
    std::optional<SampledBatch> out;
    SPIRL_RETURN_IF_ERROR(Handle(*r, &out));
    if (out) return std::move(*out);
  }
}

}  // namespace spirl::learner
