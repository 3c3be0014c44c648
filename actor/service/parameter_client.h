#pragma once
// ParameterClient: how actors and the evaluator follow the learner's policy
// (docs/protocol.md, "Learner -> actors").
//   learner PUB --(SUB, conflated: latest wins)--------------------------> Poll
//   learner snapshot ROUTER <--SnapshotRequest{have_version} on every connect-- DEALER
// Poll returns a snapshot only when its version is newer than every one seen before, so a
// slow actor never works through a backlog and never goes back to an older policy. The
// DEALER's connects are watched with a ZeroMQ socket monitor; every (re)connect sends a
// SnapshotRequest, and an unanswered request is repeated after the request timeout.
// Threading: not thread-safe; one thread calls every method (the sockets are served only
// inside Poll).

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "common/net/socket.h"
#include "common/status.h"
#include "proto/service.pb.h"

namespace spirl::actor {

struct ParameterClientOptions {
  std::string params;                               // the learner's PUB endpoint
  std::string snapshot;                             // the learner's snapshot ROUTER endpoint
  std::chrono::milliseconds request_timeout{2000};  // re-ask when a request stays unanswered
  zmq::context_t* context = nullptr;                // nullptr = net::DefaultContext()
  net::SocketOptions
      curve;  // CURVE keys (net::ApplyClientSecurity / ApplyServerSecurity); none by default
};

class ParameterClient {
 public:
  // Creates and connects both sockets and sends the first SnapshotRequest. Errors:
  // InvalidArgument for a malformed endpoint.
  static StatusOr<std::unique_ptr<ParameterClient>> Create(ParameterClientOptions options);
  ~ParameterClient();

  // Waits up to `timeout` for the first message, then takes everything already queued;
  // returns the newest snapshot with a version above version() (nullopt if none), and
  // raises version() to it whether or not the caller manages to load it.
  std::optional<proto::ParameterSnapshot> Poll(std::chrono::milliseconds timeout);
  // The newest version returned so far (0 = none); SnapshotRequests carry it.
  uint64_t version() const { return version_; }
  uint64_t requests_sent() const { return requests_sent_; }

 private:
  class ConnectMonitor;
  explicit ParameterClient(ParameterClientOptions options);
  std::optional<proto::ParameterSnapshot> PollOnce(std::chrono::milliseconds timeout);
  void SendRequest();
  void Consider(const net::Received& received, std::optional<proto::ParameterSnapshot>* best);

  using Clock = std::chrono::steady_clock;
  ParameterClientOptions options_;
  std::unique_ptr<net::Socket> sub_;
  std::unique_ptr<net::Socket> dealer_;
  std::unique_ptr<ConnectMonitor> monitor_;  // destroyed before dealer_
  uint64_t version_ = 0;
  uint64_t requests_sent_ = 0;
  std::optional<Clock::time_point> request_owed_since_;
};

}  // namespace spirl::actor
