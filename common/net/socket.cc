#include "common/net/socket.h"

namespace spirl::net {
namespace {

bool IsRouter(zmq::socket_type type) { return type == zmq::socket_type::router; }

// zmq::poll, with a signal's interruption (EINTR) read as "nothing arrived": callers loop on
// their own deadlines and stop flags, so a signal handler never aborts them with an exception.
void PollIgnoringSignals(zmq::pollitem_t* items, size_t count, std::chrono::milliseconds timeout) {
  try {
    zmq::poll(items, count, timeout);
  } catch (const zmq::error_t& e) {
    if (e.num() != EINTR) throw;
    for (size_t i = 0; i < count; ++i) items[i].revents = 0;
  }
}

}  // namespace

// The project's only call into zmq_connect. Not inlined, so ThreadSanitizer reports see this
// frame: libzmq's I/O thread reads the endpoint strings zmq_connect allocates here through
// its uninstrumented pipes, and tests/tsan.supp names this function (not the libstdc++
// functions those reads run in) to suppress that report.
[[gnu::noinline]] void ConnectThroughLibzmq(zmq::socket_t& socket, const std::string& endpoint) {
  socket.connect(endpoint);
}

zmq::context_t& DefaultContext() {
  static zmq::context_t* context =
      new zmq::context_t(1);  // never destroyed: sockets may outlive statics
  return *context;
}

Socket::Socket(zmq::socket_type type, const SocketOptions& o, zmq::context_t* context)
    : type_(type), socket_(context != nullptr ? *context : DefaultContext(), type) {
  socket_.set(zmq::sockopt::linger, 0);
  socket_.set(zmq::sockopt::maxmsgsize, o.max_message_bytes);
  socket_.set(zmq::sockopt::sndhwm, o.send_hwm);
  socket_.set(zmq::sockopt::rcvhwm, o.receive_hwm);
  socket_.set(zmq::sockopt::reconnect_ivl, o.reconnect_ms);
  socket_.set(zmq::sockopt::reconnect_ivl_max, o.reconnect_max_ms);
  if (o.heartbeat_ms > 0) {
    socket_.set(zmq::sockopt::heartbeat_ivl, o.heartbeat_ms);
    socket_.set(zmq::sockopt::heartbeat_timeout, 3 * o.heartbeat_ms);
  }
  if (o.conflate) socket_.set(zmq::sockopt::conflate, 1);
  if (!o.identity.empty()) socket_.set(zmq::sockopt::routing_id, o.identity);
  if (IsRouter(type)) socket_.set(zmq::sockopt::router_mandatory, 1);
  if (o.curve_server) {
    socket_.set(zmq::sockopt::curve_server, 1);
    socket_.set(zmq::sockopt::curve_secretkey, o.curve_secret_key);
    socket_.set(zmq::sockopt::zap_domain, "spirl");
  } else if (!o.curve_server_key.empty()) {
    socket_.set(zmq::sockopt::curve_serverkey, o.curve_server_key);
    socket_.set(zmq::sockopt::curve_publickey, o.curve_public_key);
    socket_.set(zmq::sockopt::curve_secretkey, o.curve_secret_key);
  }  // unroutable sends fail, not vanish
}

StatusOr<std::string> Socket::Bind(const std::string& endpoint) {
  try {
    socket_.bind(endpoint);
  } catch (const zmq::error_t& e) {
    if (e.num() == EADDRINUSE)
      return UnavailableError("cannot bind " + endpoint + ": address in use");
    return InvalidArgumentError("cannot bind '" + endpoint + "': " + e.what());
  }
  return socket_.get(zmq::sockopt::last_endpoint);
}

Status Socket::Connect(const std::string& endpoint) {
  try {
    ConnectThroughLibzmq(socket_, endpoint);
  } catch (const zmq::error_t& e) {
    return InvalidArgumentError("cannot connect to '" + endpoint + "': " + e.what());
  }
  return OkStatus();
}

Status Socket::Disconnect(const std::string& endpoint) {
  try {
    socket_.disconnect(endpoint);
  } catch (const zmq::error_t& e) {
    return InvalidArgumentError("cannot disconnect from '" + endpoint + "': " + e.what());
  }
  return OkStatus();
}

void Socket::SubscribeAll() { socket_.set(zmq::sockopt::subscribe, ""); }

Status Socket::Send(const proto::Message& message, std::string_view identity, bool dont_wait) {
  std::string payload;
  if (!message.SerializeToString(&payload))
    return InternalError("cannot serialise a protocol message");
  return SendBytes(payload, identity, dont_wait);
}

Status Socket::SendBytes(std::string_view payload, std::string_view identity, bool dont_wait) {
  const zmq::send_flags flags = dont_wait ? zmq::send_flags::dontwait : zmq::send_flags::none;
  try {
    if (IsRouter(type_)) {
      if (identity.empty()) return InternalError("a ROUTER send needs the peer identity");
      if (!socket_.send(zmq::buffer(identity.data(), identity.size()),
                        flags | zmq::send_flags::sndmore)) {
        return UnavailableError("peer queue full");
      }
    }
    if (!socket_.send(zmq::buffer(payload.data(), payload.size()), flags))
      return UnavailableError("peer queue full");
  } catch (const zmq::error_t& e) {
    if (e.num() == EHOSTUNREACH) return UnavailableError("peer is gone");
    return UnavailableError(std::string("send failed: ") + e.what());
  }
  return OkStatus();
}

bool Socket::ReadableNow() { return (socket_.get(zmq::sockopt::events) & ZMQ_POLLIN) != 0; }

size_t RawReceived::bytes() const {
  size_t n = 0;
  for (const zmq::message_t& f : frames) n += f.size();
  return n;
}

// Not inlined: tests/tsan.supp names this frame (the parse reads a buffer libzmq handed over).
[[gnu::noinline]] Received ParseReceived(RawReceived raw) {
  Received r;
  r.identity = std::move(raw.identity);
  r.bytes = raw.bytes();
  if (raw.frames.size() != 1) {
    r.status =
        InvalidArgumentError("expected 1 payload frame, got " + std::to_string(raw.frames.size()));
    return r;
  }
  zmq::message_t& payload = raw.frames[0];
  // "User-Id" exists only on connections a ZAP handler approved (CURVE).
  if (const char* user = zmq_msg_gets(payload.handle(), "User-Id"); user != nullptr)
    r.user_id = user;
  if (!r.message.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
    r.status = InvalidArgumentError("malformed message (" + std::to_string(payload.size()) +
                                    " bytes do not parse)");
  } else if (r.message.body_case() == proto::Message::BODY_NOT_SET) {
    r.status = InvalidArgumentError("empty message (no body)");
  }
  return r;
}

std::optional<Received> Socket::Receive(std::chrono::milliseconds timeout) {
  std::optional<RawReceived> raw = ReceiveRaw(timeout);
  if (!raw) return std::nullopt;
  return ParseReceived(std::move(*raw));
}

std::optional<RawReceived> Socket::ReceiveRaw(std::chrono::milliseconds timeout) {
  zmq::pollitem_t item{static_cast<void*>(socket_), 0, ZMQ_POLLIN, 0};
  if (!ReadableNow()) {
    PollIgnoringSignals(&item, 1, timeout);
    if ((item.revents & ZMQ_POLLIN) == 0) return std::nullopt;
  }
  std::vector<zmq::message_t> frames;
  // A message's frames arrive together, so the non-blocking reads below only fail with
  // EINTR (retried) or EAGAIN (no message).
  while (true) {
    try {
      zmq::message_t frame;
      if (!socket_.recv(frame, zmq::recv_flags::dontwait)) break;
      frames.push_back(std::move(frame));
      if (!socket_.get(zmq::sockopt::rcvmore)) break;
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) throw;
    }
  }
  if (frames.empty()) return std::nullopt;
  RawReceived raw;
  size_t first = 0;
  if (IsRouter(type_)) {
    raw.identity = frames[0].to_string();
    first = 1;
  }
  for (size_t i = first; i < frames.size(); ++i) raw.frames.push_back(std::move(frames[i]));
  return raw;
}

std::vector<bool> WaitReadable(std::span<Socket* const> sockets,
                               std::chrono::milliseconds timeout) {
  std::vector<zmq::pollitem_t> items;
  items.reserve(sockets.size());
  for (Socket* s : sockets) items.push_back({static_cast<void*>(s->raw()), 0, ZMQ_POLLIN, 0});
  std::vector<bool> ready(sockets.size(), false);
  bool any = false;
  for (size_t i = 0; i < sockets.size(); ++i) any = any || (ready[i] = sockets[i]->ReadableNow());
  if (any) return ready;
  PollIgnoringSignals(items.data(), items.size(), timeout);
  for (size_t i = 0; i < sockets.size(); ++i) ready[i] = (items[i].revents & ZMQ_POLLIN) != 0;
  return ready;
}

}  // namespace spirl::net
