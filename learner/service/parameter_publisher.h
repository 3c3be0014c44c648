#pragma once
// ParameterPublisher: the learner's side of "Learner -> actors" (docs/protocol.md):
//   Publish(version, policy) -> current snapshot -> PUB (learner.params_bind, latest wins)
//   SnapshotRequest{have_version} on the ROUTER (learner.snapshot_bind) -> the current
//     snapshot (no tensors when it is not newer than have_version)
// Versions must strictly increase. ServeRequests answers what is queued without blocking
// (timeout 0), so the learner calls it between updates and a connecting actor gets
// parameters at once; a malformed request is answered Error{reason} and serving goes on.
// Threading: one thread at a time (it owns ZeroMQ sockets).

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "common/model/policy_net.h"
#include "common/net/socket.h"
#include "common/status.h"
#include "proto/service.pb.h"

namespace spirl::learner {

struct ParameterPublisherOptions {
  std::string params_bind;    // PUB, e.g. "tcp://127.0.0.1:*"
  std::string snapshot_bind;  // ROUTER
  int64_t max_message_bytes = 64 << 20;
  zmq::context_t* context = nullptr;  // nullptr = net::DefaultContext()
  net::SocketOptions
      curve;  // CURVE keys (net::ApplyClientSecurity / ApplyServerSecurity); none by default
};

// Counters for logs and tests.
struct ParameterPublisherStats {
  uint64_t published = 0;
  uint64_t requests_served = 0;  // snapshot requests answered (with or without tensors)
  uint64_t bad_requests = 0;
};

class ParameterPublisher {
 public:
  // Binds both sockets. Errors: those of Socket::Bind (InvalidArgument, Unavailable).
  static StatusOr<std::unique_ptr<ParameterPublisher>> Bind(
      const ParameterPublisherOptions& options);

  // Makes {version, updates, env_steps, policy.State()} the current snapshot and publishes it.
  // Errors: FailedPrecondition when version is not above the current one; InvalidArgument for
  // a non-finite parameter (PackTensors).
  Status Publish(uint64_t version, uint64_t updates, uint64_t env_steps, model::PolicyNet& policy);

  // Answers the snapshot requests that arrive within `timeout` (0 = only those queued now);
  // returns how many messages were handled.
  int ServeRequests(std::chrono::milliseconds timeout = std::chrono::milliseconds(0));

  uint64_t version() const { return version_; }
  // The bound endpoints (the OS's port for "tcp://host:*").
  const std::string& params_endpoint() const { return params_endpoint_; }
  const std::string& snapshot_endpoint() const { return snapshot_endpoint_; }
  const ParameterPublisherStats& stats() const { return stats_; }

 private:
  ParameterPublisher(const ParameterPublisherOptions& options);
  void Answer(const net::Received& request);

  net::Socket pub_, router_;
  std::string params_endpoint_, snapshot_endpoint_;
  uint64_t version_ = 0;
  std::string full_;    // serialised Message{snapshot} with tensors
  std::string header_;  // the same without tensors
  ParameterPublisherStats stats_;
};

}  // namespace spirl::learner
