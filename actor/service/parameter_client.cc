#include "actor/service/parameter_client.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <vector>

#include "common/net/socket_security.h"

namespace spirl::actor {

// Counts the snapshot DEALER's completed connects (each one is a fresh learner connection).
class ParameterClient::ConnectMonitor : public zmq::monitor_t {
 public:
  int TakeConnects() {
    while (check_event(0)) {
    }
    const int n = connects_;
    connects_ = 0;
    return n;
  }

 private:
  void on_event_connected(const zmq_event_t&, const char*) override { ++connects_; }
  int connects_ = 0;
};

ParameterClient::ParameterClient(ParameterClientOptions options) : options_(std::move(options)) {}
ParameterClient::~ParameterClient() = default;

StatusOr<std::unique_ptr<ParameterClient>> ParameterClient::Create(ParameterClientOptions options) {
  if (options.params.empty() || options.snapshot.empty()) {
    return InvalidArgumentError("ParameterClient needs both the params and the snapshot endpoints");
  }
  auto client = std::unique_ptr<ParameterClient>(new ParameterClient(std::move(options)));
  net::SocketOptions sub_options;
  sub_options.conflate = true;
  net::CopyCurve(client->options_.curve, &sub_options);
  client->sub_ =
      std::make_unique<net::Socket>(zmq::socket_type::sub, sub_options, client->options_.context);
  client->sub_->SubscribeAll();
  SPIRL_RETURN_IF_ERROR(client->sub_->Connect(client->options_.params).WithContext("actor.params"));
  net::SocketOptions dealer_options;
  net::CopyCurve(client->options_.curve, &dealer_options);
  client->dealer_ = std::make_unique<net::Socket>(zmq::socket_type::dealer, dealer_options,
                                                  client->options_.context);
  static std::atomic<uint64_t> monitors{0};
  client->monitor_ = std::make_unique<ConnectMonitor>();
  const std::string monitor_address =
      "inproc://spirl-snapshot-monitor-" + std::to_string(monitors.fetch_add(1));
  try {
    client->monitor_->init(client->dealer_->raw(), monitor_address, ZMQ_EVENT_CONNECTED);
  } catch (const zmq::error_t& e) {
    return InternalError(std::string("cannot monitor the snapshot socket: ") + e.what());
  }
  SPIRL_RETURN_IF_ERROR(
      client->dealer_->Connect(client->options_.snapshot).WithContext("actor.snapshot"));
  client->SendRequest();
  return client;
}

void ParameterClient::SendRequest() {
  proto::Message m;
  m.mutable_snapshot_request()->set_have_version(version_);
  if (dealer_->Send(m).ok()) {
    ++requests_sent_;
    request_owed_since_ = Clock::now();
  }
}

void ParameterClient::Consider(const net::Received& received,
                               std::optional<proto::ParameterSnapshot>* best) {
  if (!received.status.ok()) {
    spdlog::warn("unreadable message from the learner: {}", received.status.ToString());
    return;
  }
  if (received.message.body_case() == proto::Message::kError) {
    spdlog::warn("the learner answered a snapshot request with an error: {}",
                 received.message.error().reason());
    return;
  }
  if (received.message.body_case() != proto::Message::kSnapshot) {
    spdlog::warn("unexpected message from the learner (body {}); ignored",
                 static_cast<int>(received.message.body_case()));
    return;
  }
  const proto::ParameterSnapshot& s = received.message.snapshot();
  const uint64_t best_version = best->has_value() ? (*best)->version() : version_;
  if (s.version() <= best_version) return;  // not newer (or the empty "nothing newer" reply)
  *best = s;
}

std::optional<proto::ParameterSnapshot> ParameterClient::Poll(std::chrono::milliseconds timeout) {
  try {
    return PollOnce(timeout);
  } catch (const zmq::error_t& e) {
    if (e.num() != EINTR) throw;  // a signal interrupted the wait: the caller checks its stop flag
    return std::nullopt;
  }
}

std::optional<proto::ParameterSnapshot> ParameterClient::PollOnce(
    std::chrono::milliseconds timeout) {
  for (int i = monitor_->TakeConnects(); i > 0; --i) {
    SendRequest();
    break;  // one request per batch of connects is enough
  }
  if (request_owed_since_ && Clock::now() - *request_owed_since_ > options_.request_timeout) {
    spdlog::warn("no answer to the snapshot request from {} for {} ms; asking again",
                 options_.snapshot, options_.request_timeout.count());
    SendRequest();
  }
  std::optional<proto::ParameterSnapshot> best;
  net::Socket* sockets[] = {sub_.get(), dealer_.get()};
  std::vector<bool> ready = net::WaitReadable(sockets, timeout);
  if (!ready[0] && !ready[1]) return std::nullopt;
  while (std::optional<net::Received> r = sub_->Receive(std::chrono::milliseconds(0)))
    Consider(*r, &best);
  while (std::optional<net::Received> r = dealer_->Receive(std::chrono::milliseconds(0))) {
    request_owed_since_.reset();
    Consider(*r, &best);
  }
  if (best) version_ = best->version();
  return best;
}

}  // namespace spirl::actor
