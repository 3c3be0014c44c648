#include "replay/server/replay_server.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "common/config/service_config.h"
#include "common/net/protocol.h"
#include "common/net/socket_security.h"
#include "replay/server/insert_validation.h"
#include "replay/server/transition_record.h"
#include "replay/table/fifo_selector.h"
#include "replay/table/prioritized_selector.h"
#include "replay/table/uniform_selector.h"

namespace spirl::replay {
namespace {

// How long blocked workers wait before looking at their stop flag and the checkpoint clock.
constexpr auto kWorkerSlice = std::chrono::milliseconds(100);
// The I/O thread's poll timeout (how soon it notices Stop) and its burst per socket.
constexpr auto kIoPoll = std::chrono::milliseconds(20);
constexpr int kIoBurst = 256;
constexpr uint32_t kMaxSampleBatch = 65536;
// Largest obs_dim / action_dim a hello may declare (keeps every array size within int).
constexpr uint32_t kMaxSpecDim = 1 << 16;

std::string RandomHex() {
  std::random_device device;
  const uint64_t v = (uint64_t{device()} << 32) ^ device() ^
                     static_cast<uint64_t>(Clock::now().time_since_epoch().count());
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(v));
  return hex;
}

std::string SpecString(const proto::EnvSpec& s) {
  return "{obs_dim " + std::to_string(s.obs_dim()) + ", action_dim " + std::to_string(s.action_dim()) +
         ", horizon " + std::to_string(s.horizon()) + "}";
}

bool SameSpec(const proto::EnvSpec& a, const proto::EnvSpec& b) {
  return a.obs_dim() == b.obs_dim() && a.action_dim() == b.action_dim() && a.horizon() == b.horizon();
}

std::string RunDir(const proto::ServiceConfig& config, const ReplayServerOptions& options) {
  return options.run_dir.empty() ? config.train().run().run_dir() : options.run_dir;
}

// Leaves the batch being stored (keys `pending`, the newest) out of `table`, as if its
// inserts had not happened, so the checkpoint matches the sequences (its resend is stored).
void DropPending(const std::vector<Key>& pending, TableSnapshot* table) {
  if (pending.empty()) return;
  const Key cut = pending.front();
  int64_t present = 0;
  while (!table->items.empty() && table->items.back().key >= cut) {
    table->items.pop_back();
    ++present;
  }
  const auto k = static_cast<int64_t>(pending.size());
  table->inserts -= k;
  table->evictions -= k - present;
  table->next_key = cut;
}

}  // namespace

StatusOr<std::unique_ptr<ReplayServer>> ReplayServer::Create(proto::ServiceConfig config,
                                                             ReplayServerOptions options) {
  const proto::ReplayServiceConfig& r = config.replay();
  TableOptions table_options;
  table_options.name = "replay";
  table_options.capacity = static_cast<int64_t>(config.train().replay_capacity());
  table_options.rate_limiter = RateLimiterOptions::SampleToInsertRatio(
      r.samples_per_insert(), std::max<int64_t>(1, static_cast<int64_t>(r.min_size_to_sample())), r.error_buffer());
  table_options.seed = options.seed != 0 ? options.seed : std::random_device{}();
  std::unique_ptr<ItemSelector> sampler;
  if (r.sampler() == "prioritized") {
    if (!(r.priority_exponent() >= 0) || !std::isfinite(r.priority_exponent())) {
      return InvalidArgumentError("replay.priority_exponent must be finite and >= 0");
    }
    sampler = std::make_unique<PrioritizedSelector>(r.priority_exponent());
  } else if (r.sampler() == "uniform" || r.sampler().empty()) {
    sampler = std::make_unique<UniformSelector>();
  } else {
    return InvalidArgumentError("replay.sampler must be uniform or prioritized, got '" + r.sampler() + "'");
  }
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<Table> table,
                         Table::Create(table_options, std::move(sampler), std::make_unique<FifoSelector>()));
  std::unique_ptr<ReplayServer> server(new ReplayServer(std::move(config), std::move(options)));
  server->table_ = std::move(table);
  if (server->options_.checkpoints) SPIRL_RETURN_IF_ERROR(server->RestoreCheckpoint());
  return server;
}

ReplayServer::ReplayServer(proto::ServiceConfig config, ReplayServerOptions options)
    : config_(std::move(config)),
      options_(std::move(options)),
      fingerprint_(config::ConfigFingerprint(config_)),
      instance_(RandomHex()),
      checkpoint_path_((std::filesystem::path(RunDir(config_, options_)) / "replay" / kReplayCheckpointFile).string()),
      replies_endpoint_("inproc://spirl-replay-replies-" + instance_),
      context_(options_.context != nullptr ? options_.context : &net::DefaultContext()),
      insert_queue_(options_.insert_queue_batches),
      sample_queue_(options_.sample_queue_requests) {}

ReplayServer::~ReplayServer() { (void)Stop(); }

Status ReplayServer::RestoreCheckpoint() {
  SPIRL_ASSIGN_OR_RETURN(std::optional<ReplayCheckpoint> checkpoint, ReadReplayCheckpoint(checkpoint_path_));
  if (!checkpoint) {
    spdlog::info("no checkpoint at {}, starting empty", checkpoint_path_);
    return OkStatus();
  }
  if (Status s = table_->Restore(checkpoint->table); !s.ok()) {
    return s.WithContext("cannot restore replay checkpoint " + checkpoint_path_);
  }
  std::lock_guard<std::mutex> lock(state_mu_);
  env_ = checkpoint->env;
  last_sequence_ = checkpoint->last_sequence;
  inserted_transitions_ = checkpoint->inserted_transitions;
  inserted_env_steps_ = checkpoint->inserted_env_steps;
  duplicates_dropped_ = checkpoint->duplicates_dropped;
  last_checkpoint_inserts_ = checkpoint->inserted_transitions;
  max_priority_ = checkpoint->max_priority;
  checkpointed_inserts_ = checkpoint->table.inserts;
  checkpointed_samples_ = checkpoint->table.samples;
  spdlog::info("restored {} items, {} clients' sequences, {} transitions inserted from {}",
               checkpoint->table.items.size(), checkpoint->last_sequence.size(), checkpoint->inserted_transitions,
               checkpoint_path_);
  return OkStatus();
}

StatusOr<std::string> ReplayServer::Start() {
  if (started_) return FailedPreconditionError("ReplayServer::Start called twice");
  net::SocketOptions router_options;
  router_options.max_message_bytes = config_.replay().max_message_bytes();
  router_options.send_hwm = 10000;
  router_options.receive_hwm = 10000;
  const std::string bind = options_.bind.empty() ? config_.replay().bind() : options_.bind;
  const proto::SecurityConfig& security = config_.security();
  SPIRL_RETURN_IF_ERROR(net::CheckBindAllowed(bind, security).WithContext("replay.bind"));
  SPIRL_RETURN_IF_ERROR(net::ApplyServerSecurity(security, &router_options).WithContext("security.server_key"));
  SPIRL_ASSIGN_OR_RETURN(authenticator_, net::StartAuthenticator(security, context_));
  router_ = std::make_unique<net::Socket>(zmq::socket_type::router, router_options, context_);
  SPIRL_ASSIGN_OR_RETURN(endpoint_, router_->Bind(bind));

  net::SocketOptions inproc;
  inproc.heartbeat_ms = 0;
  inproc.send_hwm = 100000;  // replies waiting for the I/O thread; workers block beyond it
  inproc.receive_hwm = 100000;
  replies_ = std::make_unique<net::Socket>(zmq::socket_type::pull, inproc, context_);
  SPIRL_RETURN_IF_ERROR(replies_->Bind(replies_endpoint_).status());
  insert_push_ = std::make_unique<net::Socket>(zmq::socket_type::push, inproc, context_);
  sample_push_ = std::make_unique<net::Socket>(zmq::socket_type::push, inproc, context_);
  SPIRL_RETURN_IF_ERROR(insert_push_->Connect(replies_endpoint_));
  SPIRL_RETURN_IF_ERROR(sample_push_->Connect(replies_endpoint_));

  started_ = true;
  next_checkpoint_ = Clock::now() + std::chrono::seconds(config_.replay().checkpoint_every_s());
  if (options_.checkpoints) checkpoint_thread_ = std::thread([this] { CheckpointLoop(); });
  insert_thread_ = std::thread([this] { InsertLoop(); });
  sample_thread_ = std::thread([this] { SampleLoop(); });
  io_thread_ = std::thread([this] { IoLoop(); });
  spdlog::info("serving on {} (instance {}, fingerprint {}, capacity {}, {} sampler, "
               "samples_per_insert {}, min_size_to_sample {})",
               endpoint_, instance_, fingerprint_, config_.train().replay_capacity(), config_.replay().sampler(),
               config_.replay().samples_per_insert(), config_.replay().min_size_to_sample());
  return endpoint_;
}

Status ReplayServer::Stop() {
  if (!started_ || stopped_) return stop_status_;
  stopped_ = true;
  // Workers first, while the I/O thread still delivers their last replies.
  stop_workers_ = true;
  insert_queue_.Close();
  sample_queue_.Close();
  table_->Close();
  insert_thread_.join();
  sample_thread_.join();
  if (options_.checkpoints) {
    checkpoint_queue_.Close();
    checkpoint_thread_.join();
    stop_status_ = WriteCheckpoint(TakeCheckpoint());
    if (!stop_status_.ok()) spdlog::error("final checkpoint failed: {}", stop_status_.ToString());
  }
  stop_io_ = true;
  io_thread_.join();
  insert_push_.reset();
  sample_push_.reset();
  replies_.reset();
  router_.reset();
  spdlog::info("stopped ({} transitions inserted, {} sampled)", inserted_transitions_.load(),
               sampled_transitions_.load());
  return stop_status_;
}

std::optional<proto::EnvSpec> ReplayServer::env_spec() const {
  std::lock_guard<std::mutex> lock(state_mu_);
  return env_;
}

proto::Stats ReplayServer::GetStats() const {
  const TableStats table = table_->stats();
  proto::Stats s;
  s.set_server_instance(instance_);
  s.set_size(static_cast<uint64_t>(table.size));
  s.set_capacity(static_cast<uint64_t>(table.capacity));
  s.set_inserted_transitions(inserted_transitions_.load());
  s.set_inserted_env_steps(inserted_env_steps_.load());
  s.set_sampled_transitions(sampled_transitions_.load());
  s.set_newest_policy_version(newest_policy_version_.load());
  s.set_duplicates_dropped(duplicates_dropped_.load());
  s.set_checkpoints(checkpoints_.load());
  s.set_last_checkpoint_inserts(last_checkpoint_inserts_.load());
  std::lock_guard<std::mutex> lock(state_mu_);
  s.set_inserts_per_s(inserts_per_s_);
  s.set_samples_per_s(samples_per_s_);
  for (const auto& [reason, count] : rejected_) (*s.mutable_rejected())[reason] = count;
  s.set_mean_staleness(staleness_count_ > 0 ? staleness_sum_ / static_cast<double>(staleness_count_) : 0.0);
  s.set_clients(static_cast<uint32_t>(clients_.size()));
  return s;
}

void ReplayServer::CountRejected(const std::string& reason, const std::string& message) {
  uint64_t count = 0;
  {
    std::lock_guard<std::mutex> lock(state_mu_);
    count = ++rejected_[reason];
  }
  // The first of each kind is a warning; a flood of them stays at debug level.
  if (count == 1) {
    spdlog::warn("rejected a message ({}): {}", reason, message);
  } else {
    spdlog::debug("rejected a message ({}): {}", reason, message);
  }
}

void ReplayServer::SendReply(net::Socket& push, const std::string& identity, const proto::Message& message) {
  std::string payload;
  if (!message.SerializeToString(&payload)) {
    spdlog::error("cannot serialise a {} reply", net::BodyName(message));
    return;
  }
  try {
    push.raw().send(zmq::buffer(identity), zmq::send_flags::sndmore);
    push.raw().send(zmq::buffer(payload), zmq::send_flags::none);
  } catch (const zmq::error_t& e) {
    spdlog::debug("reply dropped: {}", e.what());
  }
}

// ---------------------------------------------------------------------------------------
// I/O thread

void ReplayServer::IoLoop() {
  net::Socket* sockets[] = {router_.get(), replies_.get()};
  Clock::time_point last_tick = Clock::now(), last_sweep = last_tick;
  // Idle sessions are looked for a few times per timeout (at most once per 100 ms).
  const auto sweep_every = std::max<Clock::duration>(options_.session_idle_timeout / 4, std::chrono::milliseconds(100));
  uint64_t last_inserted = inserted_transitions_.load(), last_sampled = sampled_transitions_.load();
  while (!stop_io_.load()) {
    const std::vector<bool> ready = net::WaitReadable(sockets, kIoPoll);
    if (ready[1]) ForwardReplies();
    if (ready[0]) {
      for (int i = 0; i < kIoBurst; ++i) {
        std::optional<net::Received> received = router_->Receive(std::chrono::milliseconds(0));
        if (!received) break;
        HandleMessage(*received);
      }
    }
    const Clock::time_point now = Clock::now();
    if (options_.session_idle_timeout.count() > 0 && now - last_sweep >= sweep_every) {
      ExpireIdleSessions(now);
      last_sweep = now;
    }
    if (now - last_tick >= options_.stats_interval) {
      const double dt = std::chrono::duration<double>(now - last_tick).count();
      const uint64_t inserted = inserted_transitions_.load(), sampled = sampled_transitions_.load();
      {
        std::lock_guard<std::mutex> lock(state_mu_);
        inserts_per_s_ = static_cast<double>(inserted - last_inserted) / dt;
        samples_per_s_ = static_cast<double>(sampled - last_sampled) / dt;
      }
      last_inserted = inserted;
      last_sampled = sampled;
      last_tick = now;
      LogStats(now);
    }
  }
  ForwardReplies();
}

void ReplayServer::ExpireIdleSessions(Clock::time_point now) {
  uint64_t expired = 0;
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    if (now - it->second.last_seen > options_.session_idle_timeout) {
      spdlog::debug("session of '{}' expired after {} ms without a message", it->second.client_id,
                    options_.session_idle_timeout.count());
      it = sessions_.erase(it);
      ++expired;
    } else {
      ++it;
    }
  }
  if (expired > 0) {
    expired_sessions_ += expired;
    open_sessions_.store(sessions_.size());
  }
}

void ReplayServer::LogStats(Clock::time_point) {
  const proto::Stats s = GetStats();
  uint64_t rejected = 0;
  for (const auto& [reason, count] : s.rejected()) rejected += count;
  spdlog::info("size {}/{}, inserted {} ({:.0f}/s), sampled {} ({:.0f}/s), staleness {:.2f}, clients {}, "
               "sessions {} ({} expired), duplicates {}, rejected {}, checkpoints {}",
               s.size(), s.capacity(), s.inserted_transitions(), s.inserts_per_s(), s.sampled_transitions(),
               s.samples_per_s(), s.mean_staleness(), s.clients(), open_sessions_.load(), expired_sessions_.load(),
               s.duplicates_dropped(), rejected, s.checkpoints());
}

void ReplayServer::ForwardReplies() {
  zmq::socket_t& pull = replies_->raw();
  for (int i = 0; i < 4 * kIoBurst; ++i) {
    zmq::message_t identity, payload;
    if (!pull.recv(identity, zmq::recv_flags::dontwait)) return;
    if (!pull.recv(payload, zmq::recv_flags::none)) return;
    Status s = router_->SendBytes(payload.to_string_view(), identity.to_string_view(), /*dont_wait=*/true);
    if (!s.ok()) spdlog::debug("reply to a client dropped: {}", s.ToString());
  }
}

void ReplayServer::SendToClient(const std::string& identity, const proto::Message& message) {
  Status s = router_->Send(message, identity, /*dont_wait=*/true);
  if (!s.ok()) spdlog::debug("{} to a client dropped: {}", net::BodyName(message), s.ToString());
}

void ReplayServer::RejectToClient(const std::string& identity, const std::string& reason, const std::string& message) {
  CountRejected(reason, message);
  SendToClient(identity, net::MakeError(message));
}

void ReplayServer::HandleMessage(net::Received& received) {
  const std::string& identity = received.identity;
  if (!received.status.ok()) {
    RejectToClient(identity, "malformed", received.status.message());
    return;
  }
  proto::Message& message = received.message;
  if (auto seen = sessions_.find(identity); seen != sessions_.end()) seen->second.last_seen = Clock::now();
  switch (message.body_case()) {
    case proto::Message::kHello:
      HandleHello(identity, message.hello());
      return;
    case proto::Message::kStatsRequest: {
      proto::Message reply;
      *reply.mutable_stats() = GetStats();
      SendToClient(identity, reply);
      return;
    }
    case proto::Message::kInsert:
    case proto::Message::kSampleRequest:
      break;
    default:
      RejectToClient(identity, "malformed", "the replay does not accept '" + net::BodyName(message) + "' messages");
      return;
  }
  auto session = sessions_.find(identity);
  if (session == sessions_.end()) {
    RejectToClient(identity, "no_hello", "hello first");
    return;
  }
  Request request{identity, session->second.client_id, {}};
  const bool insert = message.body_case() == proto::Message::kInsert;
  if (insert) {
    if (session->second.role != proto::ACTOR) {
      RejectToClient(identity, "wrong_role", "only actors insert; '" + session->second.client_id + "' is not one");
      return;
    }
    if (!message.insert().client_id().empty() && message.insert().client_id() != session->second.client_id) {
      RejectToClient(identity, "malformed",
                     "insert names client_id '" + message.insert().client_id() + "' but the hello said '" +
                         session->second.client_id + "'");
      return;
    }
  } else {
    const uint32_t n = message.sample_request().batch_size();
    if (n == 0 || n > kMaxSampleBatch) {
      RejectToClient(identity, "malformed",
                     "sample_request batch_size must be 1.." + std::to_string(kMaxSampleBatch) + ", got " +
                         std::to_string(n));
      return;
    }
  }
  request.message = std::move(message);
  BoundedQueue<Request>& queue = insert ? insert_queue_ : sample_queue_;
  if (!queue.TryPush(request)) {
    if (stop_workers_.load()) {
      // Shutting down: no answer, so clients time out and resend to the next instance
      // instead of taking an error for a verdict on their data.
      spdlog::debug("shutting down; {} from a client dropped", insert ? "insert" : "sample request");
    } else {
      RejectToClient(identity, "busy", insert ? "insert queue full" : "sample queue full");
    }
  }
}

void ReplayServer::HandleHello(const std::string& identity, const proto::Hello& hello) {
  auto refuse = [&](const std::string& reason) {
    sessions_.erase(identity);
    open_sessions_.store(sessions_.size());
    CountRejected("refused_hello", "hello from '" + hello.client_id() + "' refused: " + reason);
    proto::Message reply;
    proto::HelloReply* r = reply.mutable_hello_reply();
    r->set_accepted(false);
    r->set_reason(reason);
    r->set_protocol_version(net::kProtocolVersion);
    r->set_server_instance(instance_);
    SendToClient(identity, reply);
  };
  if (hello.protocol_version() != net::kProtocolVersion) {
    refuse("protocol version " + std::to_string(hello.protocol_version()) + ", the replay speaks " +
           std::to_string(net::kProtocolVersion));
    return;
  }
  if (hello.config_fingerprint() != fingerprint_) {
    refuse("config fingerprint " + hello.config_fingerprint() + " differs from the replay's " + fingerprint_ +
           " (another task, agent or replay ratio)");
    return;
  }
  if (hello.client_id().empty()) {
    refuse("client_id is empty");
    return;
  }
  if (hello.role() == proto::ROLE_UNKNOWN) {
    refuse("role is unknown");
    return;
  }
  const bool fixes_spec = hello.role() == proto::ACTOR || hello.role() == proto::LEARNER;
  const proto::EnvSpec& env = hello.env();
  uint64_t last_sequence = 0;
  {
    std::unique_lock<std::mutex> lock(state_mu_);
    const bool has_env = env.obs_dim() != 0 || env.action_dim() != 0;
    std::string problem;
    if (fixes_spec && (env.obs_dim() == 0 || env.action_dim() == 0)) {
      problem = "env spec " + SpecString(env) + " has a zero dimension";
    } else if (env.obs_dim() > kMaxSpecDim || env.action_dim() > kMaxSpecDim) {
      problem = "env spec " + SpecString(env) + " exceeds " + std::to_string(kMaxSpecDim) + " floats per array";
    } else if (env_ && (fixes_spec || has_env) && !SameSpec(*env_, env)) {
      problem = "env spec " + SpecString(env) + " differs from the replay's " + SpecString(*env_);
    }
    if (!problem.empty()) {
      lock.unlock();
      refuse(problem);
      return;
    }
    if (!env_ && fixes_spec) {
      env_ = env;
      spdlog::info("env spec {} fixed by '{}'", SpecString(env), hello.client_id());
    }
    clients_.insert(hello.client_id());
    auto it = last_sequence_.find(hello.client_id());
    if (it != last_sequence_.end()) last_sequence = it->second;
  }
  sessions_[identity] = Session{hello.client_id(), hello.role(), Clock::now()};
  open_sessions_.store(sessions_.size());
  proto::Message reply;
  proto::HelloReply* r = reply.mutable_hello_reply();
  r->set_accepted(true);
  r->set_protocol_version(net::kProtocolVersion);
  r->set_last_sequence(last_sequence);
  r->set_credits(config_.replay().credits());
  r->set_server_instance(instance_);
  SendToClient(identity, reply);
  spdlog::debug("accepted '{}' (role {}), last_sequence {}", hello.client_id(),
                proto::Role_Name(hello.role()), last_sequence);
}

// ---------------------------------------------------------------------------------------
// Insert worker

void ReplayServer::InsertLoop() {
  while (!stop_workers_.load()) {
    std::optional<Request> request = insert_queue_.Pop(Clock::now() + kWorkerSlice);
    if (request) HandleInsert(*request);
    MaybeCheckpoint(false);
  }
}

void ReplayServer::HandleInsert(Request& request) {
  const proto::InsertBatch& batch = request.message.insert();
  proto::EnvSpec spec;
  uint64_t last = 0;
  {
    std::lock_guard<std::mutex> lock(state_mu_);
    if (!env_) return;  // unreachable: an accepted actor fixed it
    spec = *env_;
    auto it = last_sequence_.find(request.client_id);
    if (it != last_sequence_.end()) last = it->second;
  }
  const InsertCheck check = ValidateInsertBatch(batch, spec);
  if (!check.ok) {
    CountRejected(check.reason, "insert " + std::to_string(batch.sequence()) + " from '" + request.client_id +
                                    "': " + check.message);
    SendReply(*insert_push_, request.identity, net::MakeError(check.message));
    return;
  }
  proto::Message reply;
  proto::InsertAck* ack = reply.mutable_insert_ack();
  ack->set_sequence(batch.sequence());
  ack->set_credits(config_.replay().credits());
  if (batch.sequence() <= last) {
    ++duplicates_dropped_;
    ack->set_duplicate(true);
    SendReply(*insert_push_, request.identity, reply);
    return;
  }
  if (batch.sequence() != last + 1) {
    const std::string message = "expected sequence " + std::to_string(last + 1);
    CountRejected("sequence_gap", "insert " + std::to_string(batch.sequence()) + " from '" + request.client_id +
                                      "': " + message);
    SendReply(*insert_push_, request.identity, net::MakeError(message));
    return;
  }
  const int count = static_cast<int>(batch.count());
  std::vector<std::shared_ptr<const std::string>> payloads;
  payloads.reserve(static_cast<size_t>(count));
  uint64_t env_steps = 0, newest_version = 0;
  for (int i = 0; i < count; ++i) {
    auto payload = std::make_shared<std::string>();
    EncodeTransitionFromBatch(batch, i, spec, payload.get());
    payloads.push_back(std::move(payload));
    env_steps += batch.env_steps(i);
    newest_version = std::max(newest_version, batch.policy_version(i));
  }
  pending_keys_.clear();
  pending_keys_.reserve(payloads.size());
  while (true) {
    const Status s = table_->InsertBatch(payloads, max_priority_, Clock::now() + kWorkerSlice, &pending_keys_);
    if (s.ok()) break;
    if (s.code() == StatusCode::kUnavailable && !stop_workers_.load()) {
      MaybeCheckpoint(false);  // blocked on the rate limiter: checkpoints go on
      continue;
    }
    if (s.code() != StatusCode::kCancelled) {
      spdlog::error("insert {} from '{}' failed: {}", batch.sequence(), request.client_id, s.ToString());
      SendReply(*insert_push_, request.identity, net::MakeError(s.message()));
    }
    return;  // not acked; pending_keys_ keeps the stored part out of the checkpoint
  }
  {
    std::lock_guard<std::mutex> lock(state_mu_);
    last_sequence_[request.client_id] = batch.sequence();
  }
  inserted_transitions_ += static_cast<uint64_t>(count);
  inserted_env_steps_ += env_steps;
  if (newest_version > newest_policy_version_.load()) newest_policy_version_.store(newest_version);
  pending_keys_.clear();
  SendReply(*insert_push_, request.identity, reply);
}

void ReplayServer::MaybeCheckpoint(bool force) {
  if (!options_.checkpoints) return;
  const Clock::time_point now = Clock::now();
  if (!force && now < next_checkpoint_) return;
  next_checkpoint_ = now + std::chrono::seconds(config_.replay().checkpoint_every_s());
  const TableStats stats = table_->stats();
  if (!force && stats.inserts == checkpointed_inserts_ && stats.samples == checkpointed_samples_) return;
  ReplayCheckpoint checkpoint = TakeCheckpoint();
  const int64_t inserts = checkpoint.table.inserts, samples = checkpoint.table.samples;
  if (checkpoint_queue_.TryPush(checkpoint)) {
    checkpointed_inserts_ = inserts;
    checkpointed_samples_ = samples;
  }
}

ReplayCheckpoint ReplayServer::TakeCheckpoint() const {
  // Called on the insert worker (or after it was joined), the only writer of the table's
  // items and of the sequences, so the snapshot and the sequences are of one moment.
  ReplayCheckpoint c;
  c.table = table_->Snapshot();
  DropPending(pending_keys_, &c.table);
  {
    std::lock_guard<std::mutex> lock(state_mu_);
    c.last_sequence = last_sequence_;
    c.env = env_;
  }
  c.inserted_transitions = inserted_transitions_.load();
  c.inserted_env_steps = inserted_env_steps_.load();
  c.duplicates_dropped = duplicates_dropped_.load();
  c.max_priority = max_priority_;
  return c;
}

// ---------------------------------------------------------------------------------------
// Checkpoint thread

void ReplayServer::CheckpointLoop() {
  while (true) {
    std::optional<ReplayCheckpoint> checkpoint = checkpoint_queue_.Pop(Clock::time_point::max());
    if (!checkpoint) return;  // closed and drained
    Status s = WriteCheckpoint(*checkpoint);
    if (!s.ok()) spdlog::error("checkpoint failed: {}", s.ToString());
  }
}

Status ReplayServer::WriteCheckpoint(const ReplayCheckpoint& checkpoint) {
  const Clock::time_point start = Clock::now();
  std::error_code error;
  const std::filesystem::path dir = std::filesystem::path(checkpoint_path_).parent_path();
  std::filesystem::create_directories(dir, error);
  if (error) return UnavailableError("cannot create " + dir.string() + ": " + error.message());
  SPIRL_RETURN_IF_ERROR(WriteReplayCheckpoint(checkpoint_path_, checkpoint));
  ++checkpoints_;
  last_checkpoint_inserts_ = checkpoint.inserted_transitions;
  spdlog::info("checkpoint of {} items ({} transitions inserted) written to {} in {:.0f} ms",
               checkpoint.table.items.size(), checkpoint.inserted_transitions, checkpoint_path_,
               std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  return OkStatus();
}

// ---------------------------------------------------------------------------------------
// Sampler worker

void ReplayServer::SampleLoop() {
  while (!stop_workers_.load()) {
    std::optional<Request> request = sample_queue_.Pop(Clock::now() + kWorkerSlice);
    if (request) HandleSample(*request);
  }
}

void ReplayServer::HandleSample(const Request& request) {
  const proto::SampleRequest& sample = request.message.sample_request();
  const std::optional<proto::EnvSpec> spec = env_spec();
  if (!spec) {
    SendReply(*sample_push_, request.identity, net::MakeError("the replay has no env spec yet"));
    return;
  }
  // Blocks on the rate limiter; Stop() closes the table to release it.
  StatusOr<std::vector<SampledItem>> items = table_->Sample(sample.batch_size(), kNoDeadline);
  if (!items.ok()) {
    if (items.status().code() != StatusCode::kCancelled) {
      SendReply(*sample_push_, request.identity, net::MakeError(items.status().message()));
    }
    return;
  }
  const int n = static_cast<int>(items->size());
  proto::Message reply;
  proto::SampleBatch* b = reply.mutable_sample_batch();
  b->set_request_id(sample.request_id());
  b->set_count(static_cast<uint32_t>(n));
  b->mutable_obs()->Resize(n * static_cast<int>(spec->obs_dim()), 0.0f);
  b->mutable_next_obs()->Resize(n * static_cast<int>(spec->obs_dim()), 0.0f);
  b->mutable_action()->Resize(n * static_cast<int>(spec->action_dim()), 0.0f);
  b->mutable_reward()->Resize(n, 0.0f);
  b->mutable_done()->Resize(n, 0.0f);
  b->mutable_key()->Reserve(n);
  b->mutable_probability()->Reserve(n);
  b->mutable_policy_version()->Reserve(n);
  double staleness = 0.0;
  for (int i = 0; i < n; ++i) {
    const SampledItem& item = (*items)[static_cast<size_t>(i)];
    if (Status s = DecodeTransitionInto(*item.payload, *spec, i, b); !s.ok()) {
      spdlog::error("item {} is corrupt: {}", item.key, s.ToString());
      SendReply(*sample_push_, request.identity, net::MakeError("replay item " + std::to_string(item.key) +
                                                                    " is corrupt: " + s.message()));
      return;
    }
    b->add_key(item.key);
    b->add_probability(item.probability);
    staleness += static_cast<double>(sample.policy_version()) - static_cast<double>(b->policy_version(i));
  }
  b->set_table_size(n > 0 ? static_cast<uint64_t>(items->back().table_size) : 0);
  b->set_inserted_transitions(inserted_transitions_.load());
  b->set_inserted_env_steps(inserted_env_steps_.load());
  sampled_transitions_ += static_cast<uint64_t>(n);
  {
    std::lock_guard<std::mutex> lock(state_mu_);
    staleness_sum_ += staleness;
    staleness_count_ += static_cast<uint64_t>(n);
  }
  SendReply(*sample_push_, request.identity, reply);
}

}  // namespace spirl::replay
