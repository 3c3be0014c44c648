#pragma once
// Test doubles for the actor service's peers, built on the real net::Socket over tcp
// loopback: FakeReplay (a ROUTER following docs/protocol.md's handshake and insert rules,
// with knobs to refuse, withhold acks, go silent or restart from an older checkpoint) and
// FakeLearner (PUB + snapshot ROUTER). Each serves on its own thread, joined on destruction.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "common/net/protocol.h"
#include "common/net/socket.h"

namespace spirl::actor::fakes {

using std::chrono::milliseconds;

// A replay that stores sequences per client and answers like the real one.
class FakeReplay {
 public:
  FakeReplay() : socket_(zmq::socket_type::router) {
    endpoint_ = socket_.Bind("tcp://127.0.0.1:*").value();
    thread_ = std::thread([this] { Serve(); });
  }
  ~FakeReplay() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }

  void Refuse(std::string reason) {
    Locked([&] { refuse_ = std::move(reason); });
  }
  void SetCredits(uint32_t credits) {
    Locked([&] { credits_ = credits; });
  }
  void SetLastSequence(uint64_t last) {
    Locked([&] { last_ = last; });
  }
  // While withheld, inserts are stored but not acknowledged; releasing acknowledges what
  // was stored (one cumulative ack, sent by the server thread).
  void WithholdAcks(bool withhold) {
    Locked([&] {
      release_ = withhold_ && !withhold;
      withhold_ = withhold;
    });
  }
  void SetSilent(bool silent) {
    Locked([&] { silent_ = silent; });
  }
  // The next `n` inserts are refused for load (Error code `code`, e.g. "over_budget"), as
  // the real replay does when its byte budget or a window is full: not stored.
  void RefuseInsertsForLoad(int n, std::string code) {
    Locked([&] {
      load_refusals_ = n;
      load_code_ = std::move(code);
    });
  }
  int load_refusals_left_locked() const { return load_refusals_; }
  // A restart from an older checkpoint: new instance, clients must say hello again, and
  // only sequences <= last survive.
  void Restart(uint64_t last) {
    Locked([&] {
      instance_ = "instance-" + std::to_string(++restarts_);
      hello_done_.clear();
      last_ = std::min(last_, last);
      while (!stored_.empty() && stored_.back().first > last_) stored_.pop_back();
      while (!batches_.empty() && batches_.back().sequence() > last_) batches_.pop_back();
    });
  }

  // Waits until `pred` holds (checked under the lock after every message).
  bool WaitUntil(const std::function<bool()>& pred, milliseconds timeout = milliseconds(5000)) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, timeout, pred);
  }
  // Accessors for WaitUntil predicates (they run under the lock) and after waiting.
  uint64_t last_locked() const { return last_; }
  uint64_t max_outstanding_locked() const { return max_outstanding_; }
  int hellos_locked() const { return hellos_; }
  int stats_requests_locked() const { return stats_requests_; }
  uint64_t duplicates_locked() const { return duplicates_; }
  std::vector<std::pair<uint64_t, float>> stored() {
    std::lock_guard<std::mutex> lock(mu_);
    return stored_;
  }
  std::vector<proto::InsertBatch> batches() {
    std::lock_guard<std::mutex> lock(mu_);
    return batches_;
  }
  uint64_t max_outstanding() {
    std::lock_guard<std::mutex> lock(mu_);
    return max_outstanding_;
  }
  uint64_t duplicates() {
    std::lock_guard<std::mutex> lock(mu_);
    return duplicates_;
  }
  proto::Hello last_hello() {
    std::lock_guard<std::mutex> lock(mu_);
    return last_hello_;
  }

 private:
  template <typename F>
  void Locked(F f) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      f();
    }
    cv_.notify_all();
  }

  void Serve() {
    while (!stop_) {
      std::optional<proto::Message> release;
      std::string to;
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (release_ && !peer_.empty()) {
          release.emplace().mutable_insert_ack()->set_sequence(last_);
          release->mutable_insert_ack()->set_credits(credits_);
          acked_ = last_;
          to = peer_;
        }
        release_ = false;
      }
      if (release) (void)socket_.Send(*release, to);
      std::optional<net::Received> r = socket_.Receive(milliseconds(5));
      if (!r) continue;
      std::optional<proto::Message> reply;
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (silent_) continue;
        peer_ = r->identity;
        const proto::Message& m = r->message;
        if (m.has_hello()) {
          ++hellos_;
          last_hello_ = m.hello();
          proto::HelloReply* h = reply.emplace().mutable_hello_reply();
          h->set_protocol_version(net::kProtocolVersion);
          h->set_server_instance(instance_);
          if (!refuse_.empty()) {
            h->set_accepted(false);
            h->set_reason(refuse_);
          } else {
            h->set_accepted(true);
            h->set_last_sequence(last_);
            h->set_credits(credits_);
            hello_done_.insert(r->identity);
            acked_ = last_;
          }
        } else if (m.has_stats_request()) {
          reply.emplace().mutable_stats()->set_server_instance(instance_);
          ++stats_requests_;
        } else if (m.has_insert()) {
          const proto::InsertBatch& b = m.insert();
          if (load_refusals_ > 0) {
            --load_refusals_;
            reply = net::MakeError("full; retry later", load_code_, b.sequence());
          } else if (!hello_done_.count(r->identity)) {
            reply = net::MakeError("hello first");
          } else if (b.sequence() <= last_) {
            ++duplicates_;
            reply.emplace().mutable_insert_ack()->set_sequence(last_);
            reply->mutable_insert_ack()->set_duplicate(true);
            reply->mutable_insert_ack()->set_credits(credits_);
          } else if (b.sequence() > last_ + 1) {
            reply = net::MakeError("expected sequence " + std::to_string(last_ + 1));
          } else {
            last_ = b.sequence();
            stored_.push_back({b.sequence(), b.reward(0)});
            batches_.push_back(b);
            max_outstanding_ = std::max(max_outstanding_, last_ - acked_);
            if (!withhold_) {
              reply.emplace().mutable_insert_ack()->set_sequence(last_);
              reply->mutable_insert_ack()->set_credits(credits_);
              acked_ = last_;
            }
          }
        }
      }
      cv_.notify_all();
      if (reply) (void)socket_.Send(*reply, r->identity);
    }
  }

  net::Socket socket_;  // used by the server thread only
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::mutex mu_;
  std::condition_variable cv_;
  std::string refuse_, peer_, instance_ = "instance-0";
  uint32_t credits_ = 4;
  uint64_t last_ = 0, acked_ = 0, max_outstanding_ = 0, duplicates_ = 0;
  int hellos_ = 0, restarts_ = 0, stats_requests_ = 0;
  bool withhold_ = false, release_ = false, silent_ = false;
  int load_refusals_ = 0;
  std::string load_code_;
  std::set<std::string> hello_done_;
  std::vector<std::pair<uint64_t, float>> stored_;  // (sequence, marker = reward[0])
  std::vector<proto::InsertBatch> batches_;         // the stored batches themselves
  proto::Hello last_hello_;
  std::thread thread_;
};

// Learner side: publishes on PUB; answers every SnapshotRequest with `replies` (the newer
// ones only carry tensors, as the learner does).
class FakeLearner {
 public:
  // Binds fresh ports, or the given endpoints (a learner restarting on the same ports).
  explicit FakeLearner(const std::string& params = "tcp://127.0.0.1:*",
                       const std::string& snapshot = "tcp://127.0.0.1:*")
      : pub_(zmq::socket_type::pub), router_(zmq::socket_type::router) {
    StatusOr<std::string> p = pub_.Bind(params), r = router_.Bind(snapshot);
    if (!p.ok() || !r.ok()) return;  // ok() is false: the ports are still taken
    params_ = *p;
    snapshot_ = *r;
    thread_ = std::thread([this] { Serve(); });
  }
  bool ok() const { return thread_.joinable(); }
  ~FakeLearner() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  const std::string& params() const { return params_; }
  const std::string& snapshot() const { return snapshot_; }
  void SetReplies(std::vector<proto::ParameterSnapshot> replies) {
    std::lock_guard<std::mutex> lock(mu_);
    replies_ = std::move(replies);
  }
  void Publish(const proto::ParameterSnapshot& s) {
    std::lock_guard<std::mutex> lock(mu_);
    to_publish_.push_back(s);
  }
  int requests() const { return requests_.load(); }
  uint64_t last_have_version() const { return last_have_.load(); }

 private:
  void Serve() {
    while (!stop_) {
      std::vector<proto::ParameterSnapshot> publish;
      {
        std::lock_guard<std::mutex> lock(mu_);
        publish.swap(to_publish_);
      }
      for (const auto& s : publish) {
        proto::Message m;
        *m.mutable_snapshot() = s;
        (void)pub_.Send(m);
      }
      std::optional<net::Received> r = router_.Receive(milliseconds(5));
      if (!r || !r->message.has_snapshot_request()) continue;
      ++requests_;
      last_have_ = r->message.snapshot_request().have_version();
      std::vector<proto::ParameterSnapshot> replies;
      {
        std::lock_guard<std::mutex> lock(mu_);
        replies = replies_;
      }
      for (const auto& s : replies) {
        proto::Message m;
        *m.mutable_snapshot() = s;
        if (s.version() <= last_have_) m.mutable_snapshot()->clear_policy();
        (void)router_.Send(m, r->identity);
      }
    }
  }
  net::Socket pub_, router_;
  std::string params_, snapshot_;
  std::mutex mu_;
  std::vector<proto::ParameterSnapshot> replies_, to_publish_;
  std::atomic<int> requests_{0};
  std::atomic<uint64_t> last_have_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace spirl::actor::fakes
