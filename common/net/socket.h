#pragma once
// Socket: the thin ZeroMQ transport every daemon uses. One frame per protocol message (a
// serialised proto::Message); ROUTER sockets put the peer identity frame first. The same code
// runs over inproc:// (unit tests, one shared context) and tcp:// (between processes).
// Options set on every socket: linger 0 (closing never blocks), a receive size limit
// (oversized messages make ZeroMQ drop the peer's connection, so a garbage length prefix
// cannot exhaust memory), reconnect back-off 100 ms doubling to 5 s, and heartbeats, so a
// dead peer is noticed and a restarted one reconnected to.
// Threading: a Socket is used by one thread at a time (ZeroMQ's rule).

#include <chrono>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>
#include <zmq.hpp>

#include "common/status.h"
#include "proto/service.pb.h"

namespace spirl::net {

// The process-wide ZeroMQ context; inproc:// endpoints work between sockets made from it.
zmq::context_t& DefaultContext();

struct SocketOptions {
  int64_t max_message_bytes = 64 << 20;
  int send_hwm = 1000;  // messages queued per peer before sends block / drop
  int receive_hwm = 1000;
  int reconnect_ms = 100;
  int reconnect_max_ms = 5000;
  int heartbeat_ms = 1000;  // 0 disables heartbeats
  bool conflate = false;    // SUB: keep only the newest message (latest wins)
  std::string identity;     // DEALER: routing id the server sees (empty = random)
  // CURVE (see socket_security.h). A server sets curve_server and its secret key; a
  // ZapAuthenticator on the context decides who may connect. A client sets the server's public key
  // and its own key pair. All keys Z85.
  bool curve_server = false;
  std::string curve_public_key, curve_secret_key, curve_server_key;
};

// One received message. `status` is OK when `message` parsed; otherwise it says why the
// frames were refused (the identity is still set, so a server can answer with an Error).
struct Received {
  std::string identity;  // ROUTER: the sender's routing id
  proto::Message message;
  size_t bytes = 0;     // payload size (every frame's, for a refused multi-frame one)
  std::string user_id;  // CURVE servers: the client's public key (Z85) as ZAP approved it
  Status status;
};

// The frames of one message as they arrived, before parsing (a server can refuse a large one
// for its size without paying for the parse).
struct RawReceived {
  std::string identity;                // ROUTER: the sender's routing id
  std::vector<zmq::message_t> frames;  // the payload frames (one for a well-formed message)
  size_t bytes() const;                // every payload frame's size
};

// Parses a RawReceived into a Received (status says why it was refused).
Received ParseReceived(RawReceived raw);

class Socket {
 public:
  // `context` defaults to DefaultContext().
  explicit Socket(zmq::socket_type type, const SocketOptions& options = {},
                  zmq::context_t* context = nullptr);
  Socket(Socket&&) = default;
  Socket& operator=(Socket&&) = default;

  // Binds and returns the endpoint actually bound (the port the OS chose for "tcp://h:*").
  // Errors: InvalidArgument for a malformed endpoint, Unavailable when the address is in use.
  StatusOr<std::string> Bind(const std::string& endpoint);
  // Connects (ZeroMQ connects in the background and reconnects on its own).
  Status Connect(const std::string& endpoint);
  Status Disconnect(const std::string& endpoint);
  // SUB sockets: receive everything.
  void SubscribeAll();

  // Sends one message; ROUTER sockets need the peer's `identity`. With `dont_wait`, returns
  // Unavailable instead of blocking when the peer's queue is full (or, for ROUTER, the peer is
  // gone). Errors: Internal if the message cannot be serialised.
  Status Send(const proto::Message& message, std::string_view identity = {}, bool dont_wait = true);
  // Sends pre-serialised payload bytes.
  Status SendBytes(std::string_view payload, std::string_view identity = {}, bool dont_wait = true);

  // Waits up to `timeout` for one message; nullopt on timeout. Unparseable or multi-frame
  // garbage comes back with a non-OK status.
  std::optional<Received> Receive(std::chrono::milliseconds timeout);
  // The same, unparsed.
  std::optional<RawReceived> ReceiveRaw(std::chrono::milliseconds timeout);

  bool ReadableNow();
  zmq::socket_t& raw() { return socket_; }
  zmq::socket_type type() const { return type_; }

 private:
  zmq::socket_type type_;
  zmq::socket_t socket_;
};

// Waits until one of `sockets` is readable or `timeout` passes; returns which are readable.
std::vector<bool> WaitReadable(std::span<Socket* const> sockets, std::chrono::milliseconds timeout);

}  // namespace spirl::net
