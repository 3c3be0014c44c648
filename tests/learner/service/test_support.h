#pragma once
// Test support for the learner service: a fake replay, a condition wait, and a small random
// skill model for the demo maze.
//
// FakeReplay: a tiny replay ROUTER for the learner service's tests (the real server lives in
// replay/). It answers Hello (or refuses it) and SampleRequests with synthetic transitions
// shaped by the Hello's EnvSpec: batch i (counting from `first_batch`) is a pure function of
// i, with inserted_env_steps = (i + 1) * env_steps_per_batch and table_size = 100 + i.
// In `hold` mode it queues requests and answers only as many as Release() allows.
// Threading: one owned thread serves the socket and joins in the destructor; the counters
// and Release may be used from any thread.

#include <atomic>
#include <chrono>
#include <deque>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_set>

#include "common/config/config_errors.h"
#include "common/model/skill_model_config.h"
#include "common/model/skill_model_io.h"
#include "common/net/socket.h"
#include "common/nn/random.h"
#include "env_spec/maze_env_config.h"
#include "proto/service.pb.h"

namespace spirl::learner::testing {

struct FakeReplayOptions {
  std::string bind;           // e.g. "inproc://fake-replay-1" or "tcp://127.0.0.1:*"
  std::string refuse_reason;  // non-empty: refuse every Hello with it
  bool hold = false;          // answer only released requests
  uint64_t first_batch = 0;
  uint64_t env_steps_per_batch = 10;
  std::string instance = "fake-1";
  // Applied to batch i before it is sent (to send malformed replies).
  std::function<void(uint64_t i, proto::SampleBatch*)> corrupt;
};

// The synthetic batch i for an EnvSpec (what the fake sends, before `corrupt`).
inline proto::SampleBatch SyntheticBatch(uint64_t i, uint32_t count, const proto::EnvSpec& env,
                                         uint64_t steps_per_batch) {
  proto::SampleBatch b;
  b.set_count(count);
  nn::Rng rng(1000 + i);
  const uint32_t o = env.obs_dim(), a = env.action_dim();
  for (uint32_t k = 0; k < count * o; ++k) b.add_obs(static_cast<float>(rng.Normal()));
  for (uint32_t k = 0; k < count * a; ++k) b.add_action(static_cast<float>(rng.Uniform(-1.5, 1.5)));
  for (uint32_t k = 0; k < count; ++k) b.add_reward(static_cast<float>(rng.Uniform(0, 1)));
  for (uint32_t k = 0; k < count * o; ++k) b.add_next_obs(static_cast<float>(rng.Normal()));
  for (uint32_t k = 0; k < count; ++k) b.add_done(k % 4 == 3 ? 1.0f : 0.0f);
  for (uint32_t k = 0; k < count; ++k) b.add_policy_version(1);
  b.set_table_size(100 + i);
  b.set_inserted_transitions((i + 1) * 4);
  b.set_inserted_env_steps((i + 1) * steps_per_batch);
  return b;
}

class FakeReplay {
 public:
  explicit FakeReplay(FakeReplayOptions options)
      : options_(std::move(options)), socket_(zmq::socket_type::router) {
    // A port just released by a closed fake is freed by ZeroMQ's I/O thread a moment later.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    auto bound = socket_.Bind(options_.bind);
    while (!bound.ok() && bound.status().code() == StatusCode::kUnavailable &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(
          std::chrono::milliseconds(5));  // retrying a bind, not a timed wait
      bound = socket_.Bind(options_.bind);
    }
    if (bound.ok()) endpoint_ = *bound;
    thread_ = std::thread([this] { Serve(); });
  }
  ~FakeReplay() {
    stop_.store(true);
    thread_.join();
  }

  const std::string& endpoint() const { return endpoint_; }
  int hellos() const { return hellos_.load(); }
  int requests() const { return requests_.load(); }
  int answered() const { return answered_.load(); }
  void Release(int n) { released_.fetch_add(n); }
  proto::Hello last_hello() const {
    std::lock_guard<std::mutex> lock(mu_);
    return last_hello_;
  }

 private:
  void Serve() {
    while (!stop_.load()) {
      std::optional<net::Received> r = socket_.Receive(std::chrono::milliseconds(5));
      if (r && r->status.ok()) Handle(*r);
      while (!pending_.empty() && (!options_.hold || released_.load() > 0)) {
        if (options_.hold) released_.fetch_sub(1);
        auto [identity, request] = pending_.front();
        pending_.pop_front();
        proto::Message m;
        *m.mutable_sample_batch() =
            SyntheticBatch(next_batch_, request.batch_size(), env_, options_.env_steps_per_batch);
        m.mutable_sample_batch()->set_request_id(request.request_id());
        if (options_.corrupt) options_.corrupt(next_batch_, m.mutable_sample_batch());
        ++next_batch_;
        (void)socket_.Send(m, identity);
        answered_.fetch_add(1);
      }
    }
  }

  void Handle(const net::Received& r) {
    proto::Message reply;
    if (r.message.has_hello()) {
      {
        std::lock_guard<std::mutex> lock(mu_);
        last_hello_ = r.message.hello();
      }
      hellos_.fetch_add(1);
      proto::HelloReply* h = reply.mutable_hello_reply();
      h->set_protocol_version(r.message.hello().protocol_version());
      h->set_server_instance(options_.instance);
      if (!options_.refuse_reason.empty()) {
        h->set_accepted(false);
        h->set_reason(options_.refuse_reason);
      } else {
        h->set_accepted(true);
        h->set_credits(8);
        env_ = r.message.hello().env();
        accepted_.insert(r.identity);
      }
    } else if (r.message.has_sample_request()) {
      if (!accepted_.contains(r.identity)) {
        reply.mutable_error()->set_reason("hello first");
      } else {
        requests_.fetch_add(1);
        pending_.emplace_back(r.identity, r.message.sample_request());
        return;
      }
    } else {
      reply.mutable_error()->set_reason("unexpected message");
    }
    (void)socket_.Send(reply, r.identity);
  }

  FakeReplayOptions options_;
  net::Socket socket_;
  std::string endpoint_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<int> hellos_{0}, requests_{0}, answered_{0}, released_{0};
  mutable std::mutex mu_;
  proto::Hello last_hello_;
  // Used by the serving thread only.
  proto::EnvSpec env_;
  std::unordered_set<std::string> accepted_;
  std::deque<std::pair<std::string, proto::SampleRequest>> pending_;
  uint64_t next_batch_ = options_.first_batch;
};

// Waits until `condition` holds or `timeout` passes; returns whether it held.
inline bool WaitUntil(const std::function<bool()>& condition,
                      std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(
        std::chrono::milliseconds(1));  // polling a condition, not a timed wait
  }
  return true;
}

// Saves a random-initialised skill model for the demo maze (H = 3, nz = 2, hidden 8) to `dir`,
// as `spirl pretrain` would: enough for plumbing tests.
inline Status SaveSmallSkillModel(const std::string& dir) {
  proto::MazeEnvConfig env_config;
  env_config.set_layout("demo");
  SPIRL_ASSIGN_OR_RETURN(envs::MazeEnvOptions env_options,
                         envs::MazeEnvOptionsFromConfig(env_config));
  const ObsSpec env_spec = envs::MazeObservationSpec(env_options);
  proto::SkillModelSpec spec;
  proto::SkillModelConfig* c = spec.mutable_model();
  c->set_horizon(3);
  c->set_latent_dim(2);
  c->set_hidden(8);
  c->set_prior_layers(2);
  config::ConfigErrors errors;
  model::ResolveSkillModelConfig(c, "maze", errors);
  SPIRL_RETURN_IF_ERROR(errors.ToStatus());
  int prior_dim = 0;
  for (const std::string& part : c->prior_obs_parts()) prior_dim += env_spec.Find(part)->size;
  spec.set_domain("maze");
  spec.set_action_dim(2);
  spec.set_prior_input_dim(static_cast<uint32_t>(prior_dim));
  nn::Rng rng(1);
  model::SkillModel skill(*c, model::DimsOf(spec), &rng);
  std::filesystem::create_directories(dir);
  return model::SaveSkillModel(dir, spec, &skill);
}

}  // namespace spirl::learner::testing
