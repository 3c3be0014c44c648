#include "common/net/zap_authenticator.h"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <vector>

#include "common/net/curve_keys.h"
#include "common/net/socket.h"

namespace spirl::net {
namespace {

constexpr char kZapEndpoint[] = "inproc://zeromq.zap.01";

}  // namespace

StatusOr<std::unique_ptr<ZapAuthenticator>> ZapAuthenticator::Start(std::set<std::string> allowed,
                                                                    zmq::context_t* context) {
  zmq::socket_t socket(context != nullptr ? *context : DefaultContext(), zmq::socket_type::rep);
  socket.set(zmq::sockopt::linger, 0);
  try {
    socket.bind(kZapEndpoint);
  } catch (const zmq::error_t& e) {
    return UnavailableError(std::string("cannot start the CURVE authenticator: ") + e.what());
  }
  auto auth = std::unique_ptr<ZapAuthenticator>(
      new ZapAuthenticator(std::move(allowed), std::move(socket)));
  auth->thread_ = std::thread([a = auth.get()] { a->Serve(); });
  return auth;
}

ZapAuthenticator::~ZapAuthenticator() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void ZapAuthenticator::Serve() {
  while (!stop_.load()) {
    zmq::pollitem_t item{static_cast<void*>(socket_), 0, ZMQ_POLLIN, 0};
    try {
      zmq::poll(&item, 1, std::chrono::milliseconds(100));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      if (e.num() == ETERM) return;
      throw;
    }
    if ((item.revents & ZMQ_POLLIN) == 0) continue;
    // Request: version, request id, domain, address, routing id, mechanism, credentials...
    std::vector<zmq::message_t> frames;
    do {
      zmq::message_t frame;
      if (!socket_.recv(frame, zmq::recv_flags::dontwait)) break;
      frames.push_back(std::move(frame));
    } while (socket_.get(zmq::sockopt::rcvmore));
    // A REP socket must answer every request, even a malformed one.
    const auto frame = [&](size_t i) {
      return i < frames.size() ? frames[i].to_string() : std::string();
    };
    const std::string request_id = frame(1);
    const std::string address = frame(3);
    const std::string mechanism = frames.size() >= 6 ? frame(5) : "malformed ZAP request";
    std::string key;
    if (mechanism == "CURVE" && frames.size() >= 7 && frames[6].size() == 32) {
      char z85[41] = {};
      zmq_z85_encode(z85, static_cast<const uint8_t*>(frames[6].data()), 32);
      key = z85;
    }
    const bool ok = !key.empty() && allowed_.count(key) > 0;
    if (ok) {
      ++accepted_;
    } else {
      ++refused_;
      spdlog::warn("refused a {} connection from {}{}", mechanism, address,
                   key.empty() ? " (no CURVE key)" : " (key " + key + " is not authorized)");
    }
    const std::vector<std::string> reply = {
        "1.0", request_id, ok ? "200" : "400", ok ? "OK" : "not authorized", ok ? key : "", ""};
    for (size_t i = 0; i < reply.size(); ++i) {
      socket_.send(zmq::buffer(reply[i]),
                   i + 1 < reply.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
  }
}

StatusOr<std::set<std::string>> LoadAuthorizedKeys(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    return NotFoundError("no authorized-clients directory " + dir);
  std::set<std::string> keys;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.path().extension() != ".pub") continue;
    SPIRL_ASSIGN_OR_RETURN(std::string key, ReadCurvePublicKey(entry.path().string()));
    keys.insert(key);
  }
  if (keys.empty()) return InvalidArgumentError(dir + " holds no client public keys (*.pub)");
  return keys;
}

}  // namespace spirl::net
