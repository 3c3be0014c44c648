#pragma once
// ZapAuthenticator: the ZeroMQ authentication handler (ZAP, RFC 27) of one process's context.
// CURVE server sockets ask it about every new connection; it accepts a client whose public
// key is in the allow-list and refuses (and logs, and counts) every other one, so an unknown
// or keyless client never gets a message through. It must be started before the server
// sockets bind; only one may run per ZeroMQ context.
// Threading: owns one thread (joined in the destructor); the counters may be read anywhere.

#include <atomic>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <zmq.hpp>

#include "common/status.h"

namespace spirl::net {

class ZapAuthenticator {
 public:
  // `allowed` holds Z85 public keys. Errors: Unavailable if another handler already runs on
  // `context` (nullptr = DefaultContext()).
  static StatusOr<std::unique_ptr<ZapAuthenticator>> Start(std::set<std::string> allowed,
                                                           zmq::context_t* context = nullptr);
  ~ZapAuthenticator();
  ZapAuthenticator(const ZapAuthenticator&) = delete;
  ZapAuthenticator& operator=(const ZapAuthenticator&) = delete;

  int64_t accepted() const { return accepted_.load(); }
  int64_t refused() const { return refused_.load(); }

 private:
  ZapAuthenticator(std::set<std::string> allowed, zmq::socket_t socket)
      : allowed_(std::move(allowed)), socket_(std::move(socket)) {}
  void Serve();

  const std::set<std::string> allowed_;
  zmq::socket_t socket_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> accepted_{0}, refused_{0};
  std::thread thread_;
};

// Loads every NAME.pub file of `dir` into an allow-list. Errors: NotFound for a missing
// directory, InvalidArgument naming a malformed file, or for a directory with no keys.
StatusOr<std::set<std::string>> LoadAuthorizedKeys(const std::string& dir);

}  // namespace spirl::net
