#include "learner/service/parameter_publisher.h"

#include <spdlog/spdlog.h>

#include "common/io/tensor_io.h"
#include "common/net/protocol.h"
#include "common/net/socket_security.h"
#include "common/nn/parameter_io.h"

namespace spirl::learner {
namespace {

net::SocketOptions Options(const ParameterPublisherOptions& o) {
  net::SocketOptions s;
  s.max_message_bytes = o.max_message_bytes;
  s.send_hwm = 16;  // snapshots are big and only the newest matters
  net::CopyCurve(o.curve, &s);
  return s;
}

}  // namespace

ParameterPublisher::ParameterPublisher(const ParameterPublisherOptions& o)
    : pub_(zmq::socket_type::pub, Options(o), o.context),
      router_(zmq::socket_type::router, Options(o), o.context) {}

StatusOr<std::unique_ptr<ParameterPublisher>> ParameterPublisher::Bind(
    const ParameterPublisherOptions& options) {
  auto p = std::unique_ptr<ParameterPublisher>(new ParameterPublisher(options));
  SPIRL_ASSIGN_OR_RETURN(p->params_endpoint_, p->pub_.Bind(options.params_bind));
  SPIRL_ASSIGN_OR_RETURN(p->snapshot_endpoint_, p->router_.Bind(options.snapshot_bind));
  return p;
}

Status ParameterPublisher::Publish(uint64_t version, uint64_t updates, uint64_t env_steps,
                                   model::PolicyNet& policy) {
  if (version <= version_) {
    return FailedPreconditionError("snapshot version " + std::to_string(version) +
                                   " is not above the current " + std::to_string(version_));
  }
  proto::Message m;
  proto::ParameterSnapshot* s = m.mutable_snapshot();
  s->set_version(version);
  s->set_updates(updates);
  s->set_env_steps(env_steps);
  std::string header;
  if (!m.SerializeToString(&header)) return InternalError("cannot serialise a snapshot header");
  SPIRL_RETURN_IF_ERROR(
      io::PackTensors(nn::ValuesAsNamedTensors(policy.State()), s->mutable_policy()));
  s->mutable_policy()->set_model("sac_policy");
  s->mutable_policy()->set_version(version);
  std::string full;
  if (!m.SerializeToString(&full)) return InternalError("cannot serialise a snapshot");
  full_ = std::move(full);
  header_ = std::move(header);
  version_ = version;
  // PUB never blocks: with no subscriber or a full queue the message is dropped (the
  // SnapshotRequest path covers late joiners).
  if (Status st = pub_.SendBytes(full_); !st.ok())
    spdlog::debug("snapshot {} not published: {}", version, st.ToString());
  ++stats_.published;
  return OkStatus();
}

void ParameterPublisher::Answer(const net::Received& r) {
  if (!r.status.ok() || r.message.body_case() != proto::Message::kSnapshotRequest) {
    ++stats_.bad_requests;
    const std::string reason = !r.status.ok()
                                   ? r.status.message()
                                   : "expected snapshot_request, got " + net::BodyName(r.message);
    (void)router_.Send(net::MakeError(reason, "malformed"), r.identity);
    return;
  }
  if (version_ == 0) {
    (void)router_.Send(net::MakeError("no snapshot yet", "no_snapshot"), r.identity);
    return;
  }
  const bool newer = version_ > r.message.snapshot_request().have_version();
  if (Status s = router_.SendBytes(newer ? full_ : header_, r.identity); !s.ok()) {
    spdlog::debug("snapshot reply not sent: {}", s.ToString());
  }
  ++stats_.requests_served;
}

int ParameterPublisher::ServeRequests(std::chrono::milliseconds timeout) {
  int handled = 0;
  std::optional<net::Received> r = router_.Receive(timeout);
  while (r) {
    if (!r->identity.empty()) Answer(*r);
    ++handled;
    r = router_.Receive(std::chrono::milliseconds(0));
  }
  return handled;
}

}  // namespace spirl::learner
