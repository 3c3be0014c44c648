#include "replay/server/replay_server.h"

#include <google/protobuf/io/coded_stream.h>
#include <malloc.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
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
// Messages up to this size are parsed before the byte budget is consulted (hellos, stats
// and sample requests, typical inserts); larger ones must fit the budget before the parse.
constexpr size_t kSmallMessageBytes = 64 << 10;
// Held insert replies are released by one sync once this many have gathered (or the insert
// queue runs dry, or a batch must wait on the rate limiter).
constexpr size_t kMaxHeldReplies = 256;

std::string RandomHex() {
  std::random_device device;
  const uint64_t v = (uint64_t{device()} << 32) ^ device() ^
                     static_cast<uint64_t>(Clock::now().time_since_epoch().count());
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(v));
  return hex;
}

std::string SpecString(const proto::EnvSpec& s) {
  return "{obs_dim " + std::to_string(s.obs_dim()) + ", action_dim " +
         std::to_string(s.action_dim()) + ", horizon " + std::to_string(s.horizon()) + "}";
}

bool SameSpec(const proto::EnvSpec& a, const proto::EnvSpec& b) {
  return a.obs_dim() == b.obs_dim() && a.action_dim() == b.action_dim() &&
         a.horizon() == b.horizon();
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

// The bytes a SampleBatch reply holds per item: obs, next_obs, action, reward, done as
// floats, key, probability and policy version, and protobuf's field overhead.
int64_t SampleReplyBytesPerItem(const proto::EnvSpec& spec) {
  return 4 * (2 * static_cast<int64_t>(spec.obs_dim()) + spec.action_dim() + 2) + 3 * 10 + 16;
}

// The sequence of an InsertBatch (or the request_id of a SampleRequest) read off the first
// bytes of a serialised Message without parsing the rest, so a message refused unparsed can
// still be named in the Error. 0 when the bytes do not start that way.
[[gnu::noinline]] uint64_t PeekSequenceOrRequestId(const zmq::message_t& frame, bool* insert) {
  namespace pio = google::protobuf::io;
  pio::CodedInputStream in(static_cast<const uint8_t*>(frame.data()),
                           static_cast<int>(std::min<size_t>(frame.size(), 1 << 16)));
  const uint32_t outer = in.ReadTag();
  const int body = static_cast<int>(outer >> 3);
  *insert = body == proto::Message::kInsert;
  if ((outer & 7) != 2 ||
      (body != proto::Message::kInsert && body != proto::Message::kSampleRequest))
    return 0;
  uint32_t length = 0;
  if (!in.ReadVarint32(&length)) return 0;
  // InsertBatch: client_id = 1, sequence = 2; SampleRequest: request_id = 1.
  const uint32_t wanted = *insert ? 2 : 1;
  for (int field = 0; field < 4; ++field) {
    const uint32_t tag = in.ReadTag();
    if (tag == 0) return 0;
    if (tag == (wanted << 3)) {
      uint64_t v = 0;
      return in.ReadVarint64(&v) ? v : 0;
    }
    if ((tag & 7) == 2) {
      uint32_t n = 0;
      if (!in.ReadVarint32(&n) || !in.Skip(static_cast<int>(n))) return 0;
    } else if ((tag & 7) == 0) {
      uint64_t skip = 0;
      if (!in.ReadVarint64(&skip)) return 0;
    } else {
      return 0;
    }
  }
  return 0;
}

int64_t MaxQueuedBytes(const proto::ServiceConfig& config, const ReplayServerOptions& options);

}  // namespace

int64_t DefaultMaxQueuedBytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  const int64_t memory =
      pages > 0 && page > 0 ? static_cast<int64_t>(pages) * page : int64_t{4} << 30;
  return std::clamp<int64_t>(memory / 16, int64_t{64} << 20, int64_t{2} << 30);
}

namespace {
int64_t MaxQueuedBytes(const proto::ServiceConfig& config, const ReplayServerOptions& options) {
  if (options.max_queued_bytes > 0) return options.max_queued_bytes;
  if (config.replay().max_queued_bytes() > 0)
    return static_cast<int64_t>(config.replay().max_queued_bytes());
  return DefaultMaxQueuedBytes();
}
}  // namespace

StatusOr<std::unique_ptr<ReplayServer>> ReplayServer::Create(proto::ServiceConfig config,
                                                             ReplayServerOptions options) {
  const proto::ReplayServiceConfig& r = config.replay();
  TableOptions table_options;
  table_options.name = "replay";
  table_options.capacity = static_cast<int64_t>(config.train().replay_capacity());
  table_options.rate_limiter = RateLimiterOptions::SampleToInsertRatio(
      r.samples_per_insert(), std::max<int64_t>(1, static_cast<int64_t>(r.min_size_to_sample())),
      r.error_buffer());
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
    return InvalidArgumentError("replay.sampler must be uniform or prioritized, got '" +
                                r.sampler() + "'");
  }
  SPIRL_ASSIGN_OR_RETURN(
      std::unique_ptr<Table> table,
      Table::Create(table_options, std::move(sampler), std::make_unique<FifoSelector>()));
  if (r.has_env_spec()) {
    const proto::EnvSpec& e = r.env_spec();
    if (e.obs_dim() == 0 || e.action_dim() == 0 || e.obs_dim() > kMaxSpecDim ||
        e.action_dim() > kMaxSpecDim) {
      return InvalidArgumentError("replay.env_spec " + SpecString(e) +
                                  " needs obs_dim and action_dim in 1.." +
                                  std::to_string(kMaxSpecDim));
    }
  }
  net::ClientRoles roles;
  if (!config.security().server_key().empty()) {
    SPIRL_ASSIGN_OR_RETURN(roles, net::ClientRoles::Load(config.security().authorized_clients()));
  }
  std::unique_ptr<ReplayServer> server(new ReplayServer(std::move(config), std::move(options)));
  server->table_ = std::move(table);
  server->roles_ = std::move(roles);
  if (server->pinned_spec_) {
    MutexLock lock(&server->state_mu_);
    server->env_ = server->config_.replay().env_spec();
    server->sample_reply_bytes_per_item_ = SampleReplyBytesPerItem(*server->env_);
  }
  if (server->options_.checkpoints) SPIRL_RETURN_IF_ERROR(server->RestoreCheckpoint());
  return server;
}

ReplayServer::ReplayServer(proto::ServiceConfig config, ReplayServerOptions options)
    : config_(std::move(config)),
      options_(std::move(options)),
      fingerprint_(config::ConfigFingerprint(config_)),
      instance_(RandomHex()),
      checkpoint_path_(
          (std::filesystem::path(RunDir(config_, options_)) / "replay" / kReplayCheckpointFile)
              .string()),
      replies_endpoint_("inproc://spirl-replay-replies-" + instance_),
      context_(options_.context != nullptr ? options_.context : &net::DefaultContext()),
      pinned_spec_(config_.replay().has_env_spec()),
      insert_budget_(MaxQueuedBytes(config_, options_) - MaxQueuedBytes(config_, options_) / 4),
      sample_budget_(MaxQueuedBytes(config_, options_) / 4),
      insert_queue_(options_.insert_queue_batches),
      sample_queue_(options_.sample_queue_requests) {}

ReplayServer::~ReplayServer() { (void)Stop(); }

std::string ReplayServer::LogDir() const {
  return std::filesystem::path(checkpoint_path_).parent_path().string();
}

Status ReplayServer::RestoreCheckpoint() {
  SPIRL_ASSIGN_OR_RETURN(std::optional<ReplayCheckpoint> checkpoint,
                         ReadReplayCheckpoint(checkpoint_path_));
  const bool had_checkpoint = checkpoint.has_value();
  const int64_t checkpoint_inserts = checkpoint ? checkpoint->table.inserts : -1;
  const int64_t checkpoint_samples = checkpoint ? checkpoint->table.samples : -1;
  ReplayCheckpoint c = checkpoint ? std::move(*checkpoint) : ReplayCheckpoint{};
  const proto::EnvSpec& pinned = config_.replay().env_spec();
  if (pinned_spec_ && c.env && !SameSpec(*c.env, pinned)) {
    return FailedPreconditionError("checkpoint " + checkpoint_path_ +
                                   " holds transitions of env spec " + SpecString(*c.env) +
                                   " but replay.env_spec pins " + SpecString(pinned) +
                                   "; use another run_dir for another task");
  }
  // The insert log's segments from the checkpoint's on: batches acknowledged after it.
  const int64_t capacity = static_cast<int64_t>(config_.train().replay_capacity());
  const uint64_t before_transitions = c.inserted_transitions;
  const std::optional<proto::EnvSpec> spec = pinned_spec_ ? env_ : c.env;
  const size_t record_bytes = spec ? TransitionRecordBytes(spec->obs_dim(), spec->action_dim()) : 0;
  auto visit = [&](LoggedBatch&& batch) -> Status {
    uint64_t& last = c.last_sequence[batch.client_id];
    if (batch.sequence <= last) return OkStatus();  // stored already (in the checkpoint)
    for (const auto& t : batch.transitions) {
      if (record_bytes != 0 &&
          !IsTransitionRecordSize(t->size(), spec->obs_dim(), spec->action_dim())) {
        return DataLossError("insert log batch " + std::to_string(batch.sequence) + " of '" +
                             batch.client_id + "' holds a " + std::to_string(t->size()) +
                             "-byte transition, env spec " + SpecString(*spec) + " needs " +
                             std::to_string(record_bytes) + " (or 4 more, with a discount)");
      }
      c.table.items.push_back({c.table.next_key++, t, c.max_priority, 0});
      ++c.table.inserts;
    }
    last = batch.sequence;
    c.inserted_transitions += batch.transitions.size();
    c.inserted_env_steps += batch.env_steps;
    newest_policy_version_.store(
        std::max(newest_policy_version_.load(), batch.newest_policy_version));
    return OkStatus();
  };
  std::optional<InsertLogReplay> replayed;
  if (config_.replay().durable_acks()) {
    SPIRL_ASSIGN_OR_RETURN(replayed, ReplayInsertLog(LogDir(), c.log_segment, visit));
    restored_log_segment_ = replayed->last_segment;
    if (static_cast<int64_t>(c.table.items.size()) >
        capacity) {  // FIFO eviction, as the table would have
      const int64_t evict = static_cast<int64_t>(c.table.items.size()) - capacity;
      c.table.items.erase(c.table.items.begin(), c.table.items.begin() + evict);
      c.table.evictions += evict;
    }
  }
  if (!had_checkpoint && (!replayed || replayed->batches == 0)) {
    spdlog::info("no checkpoint at {} and no insert log, starting empty", checkpoint_path_);
    return OkStatus();
  }
  if (Status s = table_->Restore(c.table); !s.ok()) {
    return s.WithContext("cannot restore replay checkpoint " + checkpoint_path_ +
                         " and its insert log");
  }
  MutexLock lock(&state_mu_);
  if (!pinned_spec_) env_ = c.env;
  if (env_) sample_reply_bytes_per_item_ = SampleReplyBytesPerItem(*env_);
  last_sequence_ = c.last_sequence;
  inserted_transitions_ = c.inserted_transitions;
  inserted_env_steps_ = c.inserted_env_steps;
  duplicates_dropped_ = c.duplicates_dropped;
  last_checkpoint_inserts_ = before_transitions;
  max_priority_ = c.max_priority;
  if (replayed) log_replayed_batches_ = replayed->batches;
  // The log's batches are not in the checkpoint file yet: the first periodic one takes them.
  checkpointed_inserts_ = checkpoint_inserts;
  checkpointed_samples_ = checkpoint_samples;
  spdlog::info(
      "restored {} items, {} clients' sequences, {} transitions inserted from {} and {} insert log "
      "batches ({} transitions) after it",
      c.table.items.size(), c.last_sequence.size(), c.inserted_transitions, checkpoint_path_,
      replayed ? replayed->batches : 0, c.inserted_transitions - before_transitions);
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
  SPIRL_RETURN_IF_ERROR(
      net::ApplyServerSecurity(security, &router_options).WithContext("security.server_key"));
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
  commit_push_ = std::make_unique<net::Socket>(zmq::socket_type::push, inproc, context_);
  SPIRL_RETURN_IF_ERROR(commit_push_->Connect(replies_endpoint_));
  SPIRL_RETURN_IF_ERROR(sample_push_->Connect(replies_endpoint_));

  if (options_.checkpoints && config_.replay().durable_acks()) {
    auto log = InsertLog::Open(LogDir(), restored_log_segment_ + 1);
    if (!log.ok()) return log.status().WithContext("cannot open the insert log");
    log_ = std::move(log).value();
  }
  // Described before the threads start: they change env_ (unpinned) and the log's segment.
  const std::string spec_text = pinned_spec_ ? SpecString(config_.replay().env_spec()) + " pinned"
                                             : std::string("set by the first actor or learner");
  const std::string acks_text =
      log_ ? "durable (insert log segment " + std::to_string(log_->segment()) + ")"
           : std::string("in-memory");
  started_ = true;
  last_trim_ = Clock::now();
  next_checkpoint_ = Clock::now() + std::chrono::seconds(config_.replay().checkpoint_every_s());
  if (options_.checkpoints) checkpoint_thread_ = std::thread([this] { CheckpointLoop(); });
  if (log_) commit_thread_ = std::thread([this] { CommitLoop(); });
  insert_thread_ = std::thread([this] { InsertLoop(); });
  sample_thread_ = std::thread([this] { SampleLoop(); });
  io_thread_ = std::thread([this] { IoLoop(); });
  spdlog::info(
      "serving on {} (instance {}, fingerprint {}, capacity {}, {} sampler, "
      "samples_per_insert {}, min_size_to_sample {}, env spec {}, {} acks, byte budget {} MiB)",
      endpoint_, instance_, fingerprint_, config_.train().replay_capacity(),
      config_.replay().sampler(), config_.replay().samples_per_insert(),
      config_.replay().min_size_to_sample(), spec_text, acks_text, max_queued_bytes() >> 20);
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
  if (commit_thread_.joinable()) {
    {
      MutexLock lock(&commit_mu_);
      stop_committer_ = true;
    }
    commit_cv_.notify_all();
    commit_thread_.join();
  }
  if (options_.checkpoints) {
    checkpoint_queue_.Close();
    checkpoint_thread_.join();
    if (log_ && log_error_.ok()) {
      // The final checkpoint holds everything: the log restarts empty after it.
      if (StatusOr<uint64_t> segment = log_->Rotate(); !segment.ok()) log_error_ = segment.status();
    }
    stop_status_ = WriteCheckpoint(TakeCheckpoint());
    if (!stop_status_.ok()) spdlog::error("final checkpoint failed: {}", stop_status_.ToString());
  }
  stop_io_ = true;
  io_thread_.join();
  insert_push_.reset();
  commit_push_.reset();
  sample_push_.reset();
  replies_.reset();
  router_.reset();
  spdlog::info("stopped ({} transitions inserted, {} sampled)", inserted_transitions_.load(),
               sampled_transitions_.load());
  return stop_status_;
}

std::optional<proto::EnvSpec> ReplayServer::env_spec() const {
  MutexLock lock(&state_mu_);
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
  s.set_queued_bytes(
      static_cast<uint64_t>(std::max<int64_t>(0, insert_budget_.used() + sample_budget_.used())));
  s.set_peak_queued_bytes(static_cast<uint64_t>(insert_budget_.peak() + sample_budget_.peak()));
  s.set_max_queued_bytes(static_cast<uint64_t>(max_queued_bytes()));
  const uint64_t syncs = log_syncs_.load();
  s.set_log_syncs(syncs);
  s.set_mean_log_sync_ms(syncs > 0 ? static_cast<double>(log_sync_micros_.load()) / 1000.0 /
                                         static_cast<double>(syncs)
                                   : 0.0);
  s.set_log_replayed_batches(log_replayed_batches_.load());
  MutexLock lock(&state_mu_);
  s.set_inserts_per_s(inserts_per_s_);
  s.set_samples_per_s(samples_per_s_);
  for (const auto& [reason, count] : rejected_) (*s.mutable_rejected())[reason] = count;
  s.set_mean_staleness(staleness_count_ > 0 ? staleness_sum_ / static_cast<double>(staleness_count_)
                                            : 0.0);
  s.set_clients(static_cast<uint32_t>(clients_.size()));
  return s;
}

void ReplayServer::CountRejected(const std::string& reason, const std::string& message) {
  uint64_t count = 0;
  {
    MutexLock lock(&state_mu_);
    count = ++rejected_[reason];
  }
  // The first of each kind is a warning; a flood of them stays at debug level.
  if (count == 1) {
    spdlog::warn("rejected a message ({}): {}", reason, message);
  } else {
    spdlog::debug("rejected a message ({}): {}", reason, message);
  }
}

void ReplayServer::SendReply(net::Socket& push, const std::string& identity,
                             const proto::Message& message) {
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
  const auto sweep_every =
      std::max<Clock::duration>(options_.session_idle_timeout / 4, std::chrono::milliseconds(100));
  uint64_t last_inserted = inserted_transitions_.load(), last_sampled = sampled_transitions_.load();
  while (!stop_io_.load()) {
    const std::vector<bool> ready = net::WaitReadable(sockets, kIoPoll);
    if (ready[1]) ForwardReplies();
    if (ready[0]) ReceiveBurst();
    const Clock::time_point now = Clock::now();
    MaybeTrimMemory(now);
    if (!deferred_hellos_.empty()) AnswerDeferredHellos();
    if (options_.session_idle_timeout.count() > 0 && now - last_sweep >= sweep_every) {
      ExpireIdleSessions(now);
      last_sweep = now;
    }
    if (now - last_tick >= options_.stats_interval) {
      const double dt = std::chrono::duration<double>(now - last_tick).count();
      const uint64_t inserted = inserted_transitions_.load(), sampled = sampled_transitions_.load();
      {
        MutexLock lock(&state_mu_);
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

void ReplayServer::ReceiveBurst() {
  for (int i = 0; i < kIoBurst; ++i) {
    std::optional<net::RawReceived> raw = router_->ReceiveRaw(std::chrono::milliseconds(0));
    if (!raw) return;
    const size_t bytes = raw->bytes();
    // A large message must fit the budget before it is parsed (its parse would double it);
    // refused, it is dropped unparsed, so a flood of them costs little.
    ByteBudget::Reservation reservation;
    if (bytes > kSmallMessageBytes) {
      large_bytes_since_trim_ += static_cast<int64_t>(bytes);
      // Large messages are inserts (or garbage): charged to the inserts' share.
      std::optional<ByteBudget::Reservation> r =
          insert_budget_.TryReserve(static_cast<int64_t>(bytes));
      if (!r) {
        const std::string identity = raw->identity;
        bool insert = false;
        const uint64_t id =
            raw->frames.size() == 1 ? PeekSequenceOrRequestId(raw->frames[0], &insert) : 0;
        raw.reset();
        RejectToClient(identity, "over_budget",
                       "a " + std::to_string(bytes) +
                           "-byte message does not fit the replay's byte budget (" +
                           std::to_string(insert_budget_.used()) + " of the " +
                           std::to_string(insert_budget_.limit()) +
                           " bytes inserts may hold in use); retry later",
                       insert ? id : 0, insert ? 0 : id);
        continue;
      }
      reservation = std::move(*r);
    }
    net::Received received = net::ParseReceived(std::move(*raw));
    HandleMessage(received, std::move(reservation));
  }
}

void ReplayServer::MaybeTrimMemory(Clock::time_point now) {
  // After large messages, give the freed heap back to the system (glibc keeps it otherwise),
  // at most once a second and only once little is queued.
  const int64_t used = insert_budget_.used() + sample_budget_.used();
  if (large_bytes_since_trim_ == 0 || used > (int64_t{1} << 20) ||
      now - last_trim_ < std::chrono::seconds(1)) {
    return;
  }
  ::malloc_trim(0);
  last_trim_ = now;
  large_bytes_since_trim_ = 0;
}

void ReplayServer::ExpireIdleSessions(Clock::time_point now) {
  uint64_t expired = 0;
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    // A session waiting for replies (an ack behind the log's sync or the rate limiter, a
    // sample the limiter holds) is not idle, however long that takes.
    const bool waiting = it->second.inserts.used() > 0 || it->second.samples.used() > 0;
    if (!waiting && now - it->second.last_seen > options_.session_idle_timeout) {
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
  // Counters of clients with nothing in flight (no Slot shares their count) can go.
  std::erase_if(client_inserts_, [](const auto& entry) { return entry.second.used() == 0; });
}

void ReplayServer::LogStats(Clock::time_point) {
  const proto::Stats s = GetStats();
  uint64_t rejected = 0;
  for (const auto& [reason, count] : s.rejected()) rejected += count;
  spdlog::info(
      "size {}/{}, inserted {} ({:.0f}/s), sampled {} ({:.0f}/s), staleness {:.2f}, clients {}, "
      "sessions {} ({} expired), duplicates {}, rejected {}, checkpoints {}",
      s.size(), s.capacity(), s.inserted_transitions(), s.inserts_per_s(), s.sampled_transitions(),
      s.samples_per_s(), s.mean_staleness(), s.clients(), open_sessions_.load(),
      expired_sessions_.load(), s.duplicates_dropped(), rejected, s.checkpoints());
}

void ReplayServer::ForwardReplies() {
  zmq::socket_t& pull = replies_->raw();
  for (int i = 0; i < 4 * kIoBurst; ++i) {
    zmq::message_t identity, payload;
    if (!pull.recv(identity, zmq::recv_flags::dontwait)) return;
    if (!pull.recv(payload, zmq::recv_flags::none)) return;
    Status s =
        router_->SendBytes(payload.to_string_view(), identity.to_string_view(), /*dont_wait=*/true);
    if (!s.ok()) spdlog::debug("reply to a client dropped: {}", s.ToString());
  }
}

void ReplayServer::SendToClient(const std::string& identity, const proto::Message& message) {
  Status s = router_->Send(message, identity, /*dont_wait=*/true);
  if (!s.ok()) spdlog::debug("{} to a client dropped: {}", net::BodyName(message), s.ToString());
}

void ReplayServer::RejectToClient(const std::string& identity, const std::string& code,
                                  const std::string& message, uint64_t sequence,
                                  uint64_t request_id) {
  CountRejected(code, message);
  SendToClient(identity, net::MakeError(message, code, sequence, request_id));
}

void ReplayServer::RefuseRequest(const std::string& identity, const proto::Message& message,
                                 const std::string& code, const std::string& reason) {
  const bool insert = message.body_case() == proto::Message::kInsert;
  RejectToClient(identity, code, reason, insert ? message.insert().sequence() : 0,
                 insert ? 0 : message.sample_request().request_id());
}

void ReplayServer::HandleMessage(net::Received& received, ByteBudget::Reservation bytes) {
  const std::string& identity = received.identity;
  if (!received.status.ok()) {
    RejectToClient(identity, "malformed", received.status.message());
    return;
  }
  proto::Message& message = received.message;
  auto session = sessions_.find(identity);
  if (session != sessions_.end()) session->second.last_seen = Clock::now();
  switch (message.body_case()) {
    case proto::Message::kHello:
      HandleHello(identity, received.user_id, message.hello());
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
      RejectToClient(identity, "malformed",
                     "the replay does not accept '" + net::BodyName(message) + "' messages");
      return;
  }
  if (session == sessions_.end()) {
    RefuseRequest(identity, message, "no_hello", "hello first");
    return;
  }
  Session& who = session->second;
  const bool insert = message.body_case() == proto::Message::kInsert;
  if (insert && who.role != proto::ACTOR) {
    RefuseRequest(
        identity, message, "wrong_role",
        "only actors insert; '" + who.client_id + "' said hello as " + net::RoleWord(who.role));
    return;
  }
  if (!insert && who.role != proto::LEARNER) {
    RefuseRequest(
        identity, message, "wrong_role",
        "only learners sample; '" + who.client_id + "' said hello as " + net::RoleWord(who.role));
    return;
  }
  std::optional<proto::EnvSpec> spec;
  {
    MutexLock lock(&state_mu_);
    spec = env_;
  }
  int64_t charge = static_cast<int64_t>(received.bytes);
  if (insert) {
    const proto::InsertBatch& batch = message.insert();
    if (!batch.client_id().empty() && batch.client_id() != who.client_id) {
      RefuseRequest(identity, message, "malformed",
                    "insert names client_id '" + batch.client_id() + "' but the hello said '" +
                        who.client_id + "'");
      return;
    }
    // Checked here, not behind the insert worker, so a refusal is never held up by the rate
    // limiter holding someone else's insert.
    if (!spec) {
      RefuseRequest(identity, message, "internal", "the replay has no env spec yet");
      return;
    }
    {
      const InsertCheck check = ValidateInsertBatch(batch, *spec);
      if (!check.ok) {
        RefuseRequest(identity, message, check.reason,
                      "insert " + std::to_string(batch.sequence()) + " from '" + who.client_id +
                          "': " + check.message);
        return;
      }
    }
  } else {
    const uint32_t n = message.sample_request().batch_size();
    if (n == 0 || n > kMaxSampleBatch) {
      RefuseRequest(identity, message, "malformed",
                    "sample_request batch_size must be 1.." + std::to_string(kMaxSampleBatch) +
                        ", got " + std::to_string(n));
      return;
    }
    charge += static_cast<int64_t>(n) * sample_reply_bytes_per_item_;  // the reply it will become
  }
  std::optional<RequestSlots::Slot> slot = insert ? who.inserts.TryTake() : who.samples.TryTake();
  if (!slot) {
    RefuseRequest(identity, message, "over_credit",
                  insert ? "'" + who.client_id + "' has " + std::to_string(who.inserts.limit()) +
                               " insert batches unacknowledged already (twice its credits)"
                         : "'" + who.client_id + "' has " + std::to_string(who.samples.limit()) +
                               " sample requests pending already (replay.max_pending_samples)");
    return;
  }
  // Small messages are charged now, large ones were before their parse; a sample request
  // also reserves the reply it will become.
  if (!insert) bytes.Release();  // a (padded) sample request charged as an insert before its parse
  const int64_t more = charge - bytes.bytes();
  ByteBudget& budget = insert ? insert_budget_ : sample_budget_;
  if (more > 0 && !budget.TryGrow(&bytes, more)) {
    RefuseRequest(identity, message, "over_budget",
                  std::string("the replay's byte budget for ") +
                      (insert ? "inserts" : "sample requests") + " is full (" +
                      std::to_string(budget.used()) + " of " + std::to_string(budget.limit()) +
                      " bytes queued or in flight); retry later");
    return;
  }
  Request request{identity, who.client_id, {}, {}, std::move(*slot), {}};
  if (insert) {
    auto [counter, added] =
        client_inserts_.try_emplace(who.client_id, std::numeric_limits<int>::max());
    request.client_slot = *counter->second.TryTake();
  }
  request.message = std::move(message);
  request.bytes = std::move(bytes);
  BoundedQueue<Request>& queue = insert ? insert_queue_ : sample_queue_;
  if (!queue.TryPush(request)) {
    if (stop_workers_.load()) {
      // Shutting down: no answer, so clients time out and resend to the next instance
      // instead of taking an error for a verdict on their data.
      spdlog::debug("shutting down; {} from a client dropped",
                    insert ? "insert" : "sample request");
    } else {
      RefuseRequest(identity, request.message, "busy",
                    insert ? "insert queue full" : "sample queue full");
    }
  }
}

void ReplayServer::HandleHello(const std::string& identity, const std::string& user_id,
                               const proto::Hello& hello) {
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
    refuse("config fingerprint " + hello.config_fingerprint() + " differs from the replay's " +
           fingerprint_ + " (another task, agent or replay ratio)");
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
  if (Status allowed = roles_.Check(user_id, hello.role()); !allowed.ok()) {
    refuse(allowed.message());
    return;
  }
  const bool fixes_spec = hello.role() == proto::ACTOR || hello.role() == proto::LEARNER;
  const proto::EnvSpec& env = hello.env();
  {
    MutexLock lock(&state_mu_);
    const bool has_env = env.obs_dim() != 0 || env.action_dim() != 0;
    std::string problem;
    if (fixes_spec && (env.obs_dim() == 0 || env.action_dim() == 0)) {
      problem = "env spec " + SpecString(env) + " has a zero dimension";
    } else if (env.obs_dim() > kMaxSpecDim || env.action_dim() > kMaxSpecDim) {
      problem = "env spec " + SpecString(env) + " exceeds " + std::to_string(kMaxSpecDim) +
                " floats per array";
    } else if (env_ && (fixes_spec || has_env) && !SameSpec(*env_, env)) {
      problem = "env spec " + SpecString(env) + " differs from the replay's " + SpecString(*env_) +
                (pinned_spec_ ? " (pinned by replay.env_spec)"
                              : " (fixed by the first actor or learner)");
    }
    if (!problem.empty()) {
      lock.Unlock();
      refuse(problem);
      return;
    }
    if (!env_ && fixes_spec) {
      env_ = env;
      sample_reply_bytes_per_item_ = SampleReplyBytesPerItem(env);
      spdlog::warn("env spec {} fixed by '{}' (set replay.env_spec to pin it)", SpecString(env),
                   hello.client_id());
    }
    clients_.insert(hello.client_id());
  }
  Session& session = sessions_[identity];
  session.client_id = hello.client_id();
  session.role = hello.role();
  session.last_seen = Clock::now();
  // Twice the credit window: acks of batches sent before a re-handshake on this connection
  // (or before a restart of an actor with the same routing id) can arrive after it, and a
  // client that counts them as acks of its new batches runs up to one window ahead.
  session.inserts = RequestSlots(static_cast<int>(2 * config_.replay().credits()));
  session.samples =
      RequestSlots(static_cast<int>(std::max<uint32_t>(1, config_.replay().max_pending_samples())));
  open_sessions_.store(sessions_.size());
  std::erase_if(deferred_hellos_, [&](const DeferredHello& d) { return d.identity == identity; });
  auto pending = client_inserts_.find(hello.client_id());
  if (hello.role() == proto::ACTOR && pending != client_inserts_.end() &&
      pending->second.used() > 0) {
    spdlog::debug("hello from '{}' answered once its {} queued batches are stored",
                  hello.client_id(), pending->second.used());
    deferred_hellos_.push_back({identity, hello.client_id()});
    return;
  }
  AnswerHello(identity, hello.client_id());
}

void ReplayServer::AnswerHello(const std::string& identity, const std::string& client_id) {
  uint64_t last_sequence = 0;
  {
    MutexLock lock(&state_mu_);
    auto it = last_sequence_.find(client_id);
    if (it != last_sequence_.end()) last_sequence = it->second;
  }
  proto::Message reply;
  proto::HelloReply* r = reply.mutable_hello_reply();
  r->set_accepted(true);
  r->set_protocol_version(net::kProtocolVersion);
  r->set_last_sequence(last_sequence);
  r->set_credits(config_.replay().credits());
  r->set_server_instance(instance_);
  if (const std::optional<proto::EnvSpec> held = env_spec()) *r->mutable_env() = *held;
  SendToClient(identity, reply);
  spdlog::debug("accepted '{}', last_sequence {}", client_id, last_sequence);
}

void ReplayServer::AnswerDeferredHellos() {
  std::erase_if(deferred_hellos_, [&](const DeferredHello& d) {
    auto session = sessions_.find(d.identity);
    if (session == sessions_.end() || session->second.client_id != d.client_id)
      return true;  // gone
    auto pending = client_inserts_.find(d.client_id);
    if (pending != client_inserts_.end() && pending->second.used() > 0)
      return false;  // still waiting
    AnswerHello(d.identity, d.client_id);
    return true;
  });
}

// ---------------------------------------------------------------------------------------
// Insert worker

void ReplayServer::InsertLoop() {
  while (!stop_workers_.load()) {
    // With replies held for the log's sync, look for more work without waiting: the sync
    // comes as soon as the queue runs dry.
    const auto wait = held_.empty() ? kWorkerSlice : std::chrono::milliseconds(0);
    std::optional<Request> request = insert_queue_.Pop(Clock::now() + wait);
    if (request) HandleInsert(*request);
    // Hand the stored batches to the committer whenever it is free (its sync then overlaps
    // the next batches' storing), else once the queue runs dry or enough have gathered.
    if (!held_.empty() && (!request || held_.size() >= kMaxHeldReplies || CommitterIdle()))
      CommitHeldReplies();
    MaybeCheckpoint(false);
  }
  CommitHeldReplies();  // what was stored before the stop
  WaitCommitterIdle();
}

void ReplayServer::Hold(Request& request, proto::Message reply) {
  held_.push_back(HeldReply{std::move(request.identity), std::move(reply), std::move(request.bytes),
                            std::move(request.slot), std::move(request.client_slot)});
}

void ReplayServer::RefuseUndurableAck(const Status& log_error, HeldReply* held) {
  if (!held->message.has_insert_ack() || held->message.insert_ack().duplicate()) return;
  // Stored in memory but not durably: no ack (the client keeps the batch).
  held->message = net::MakeError("the replay's insert log failed: " + log_error.message(),
                                 "internal", held->message.insert_ack().sequence());
}

Status ReplayServer::LogError() const {
  if (!log_error_.ok()) return log_error_;
  MutexLock lock(&commit_mu_);
  return commit_error_;
}

void ReplayServer::CommitHeldReplies() {
  if (held_.empty()) return;
  if (!log_) {  // acks mean "in memory": send them now
    for (HeldReply& held : held_) {
      held.slot.Release();
      held.bytes.Release();
      held.client_slot.Release();
      SendReply(*insert_push_, held.identity, held.message);
    }
    held_.clear();
    return;
  }
  if (log_error_.ok()) {
    log_error_ = log_->Write();  // the committer's fdatasync makes it durable
    if (!log_error_.ok())
      spdlog::error("the insert log failed; refusing inserts from now on: {}",
                    log_error_.ToString());
  }
  if (!log_error_.ok()) {
    for (HeldReply& held : held_) RefuseUndurableAck(log_error_, &held);
  }
  {
    MutexLock lock(&commit_mu_);
    for (HeldReply& held : held_) commit_queue_.push_back(std::move(held));
  }
  commit_cv_.notify_all();
  held_.clear();
}

bool ReplayServer::CommitterIdle() const {
  if (!log_) return true;
  MutexLock lock(&commit_mu_);
  return commit_queue_.empty() && !committing_;
}

void ReplayServer::WaitCommitterIdle() {
  MutexLock lock(&commit_mu_);
  while (!commit_queue_.empty() || committing_) lock.Wait(&commit_cv_);
}

void ReplayServer::CommitLoop() {
  while (true) {
    std::vector<HeldReply> group;
    Status error;
    {
      MutexLock lock(&commit_mu_);
      while (!stop_committer_ && commit_queue_.empty()) lock.Wait(&commit_cv_);
      if (commit_queue_.empty()) return;  // stopping, and nothing left
      group.swap(commit_queue_);
      committing_ = true;
      error = commit_error_;
    }
    // One sync for every batch written so far: this group's, and any the worker wrote since.
    if (error.ok()) {
      error = log_->SyncWritten();
      log_syncs_.store(log_->syncs());
      log_sync_micros_.store(log_->sync_micros());
      if (!error.ok())
        spdlog::error("the insert log failed; refusing inserts from now on: {}", error.ToString());
    }
    for (HeldReply& held : group) {
      if (!error.ok()) RefuseUndurableAck(error, &held);
      // The window and the bytes come back before the reply leaves, so a client answered at
      // once may send its next batch without being refused.
      held.slot.Release();
      held.bytes.Release();
      held.client_slot.Release();
      SendReply(*commit_push_, held.identity, held.message);
    }
    {
      MutexLock lock(&commit_mu_);
      if (!error.ok() && commit_error_.ok()) commit_error_ = error;
      committing_ = false;
    }
    commit_cv_.notify_all();
  }
}

void ReplayServer::HandleInsert(Request& request) {
  const proto::InsertBatch& batch = request.message.insert();
  proto::EnvSpec spec;
  uint64_t last = 0;
  {
    MutexLock lock(&state_mu_);
    if (!env_) return;  // unreachable: an accepted actor fixed it
    spec = *env_;
    auto it = last_sequence_.find(request.client_id);
    if (it != last_sequence_.end()) last = it->second;
  }
  if (const Status failed = LogError(); !failed.ok()) {
    CountRejected("internal", "insert " + std::to_string(batch.sequence()) + " from '" +
                                  request.client_id + "': the insert log failed");
    Hold(request, net::MakeError("the replay's insert log failed: " + failed.message(), "internal",
                                 batch.sequence()));
    return;
  }
  proto::Message reply;
  proto::InsertAck* ack = reply.mutable_insert_ack();
  ack->set_sequence(batch.sequence());
  ack->set_credits(config_.replay().credits());
  if (batch.sequence() <= last) {
    // Acked only with the held replies, so never before the original's sync.
    ++duplicates_dropped_;
    ack->set_duplicate(true);
    Hold(request, std::move(reply));
    return;
  }
  if (batch.sequence() != last + 1) {
    const std::string message = "expected sequence " + std::to_string(last + 1);
    CountRejected("sequence_gap", "insert " + std::to_string(batch.sequence()) + " from '" +
                                      request.client_id + "': " + message);
    Hold(request, net::MakeError(message, "sequence_gap", batch.sequence()));
    return;
  }
  const int count = static_cast<int>(batch.count());
  LoggedBatch logged;
  logged.client_id = request.client_id;
  logged.sequence = batch.sequence();
  logged.transitions.reserve(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    auto payload = std::make_shared<std::string>();
    EncodeTransitionFromBatch(batch, i, spec, payload.get());
    logged.transitions.push_back(std::move(payload));
    logged.env_steps += batch.env_steps(i);
    logged.newest_policy_version = std::max(logged.newest_policy_version, batch.policy_version(i));
  }
  pending_keys_.clear();
  pending_keys_.reserve(logged.transitions.size());
  bool waited = false;
  while (true) {
    const Status s = table_->InsertBatch(logged.transitions, max_priority_,
                                         Clock::now() + kWorkerSlice, &pending_keys_);
    if (s.ok()) break;
    if (s.code() == StatusCode::kUnavailable && !stop_workers_.load()) {
      // Blocked on the rate limiter: the replies already held go out first, and
      // checkpoints go on.
      if (!waited) CommitHeldReplies();
      waited = true;
      MaybeCheckpoint(false);
      continue;
    }
    if (s.code() != StatusCode::kCancelled) {
      spdlog::error("insert {} from '{}' failed: {}", batch.sequence(), request.client_id,
                    s.ToString());
      Hold(request, net::MakeError(s.message(), "internal", batch.sequence()));
    }
    return;  // not acked; pending_keys_ keeps the stored part out of the checkpoint
  }
  // Into the log after the table, so a checkpoint taken while this batch waited on the rate
  // limiter (which leaves it out) never loses the batch: its record goes to the new segment.
  if (log_) {
    log_error_ = log_->Append(logged);
    if (!log_error_.ok()) spdlog::error("the insert log failed: {}", log_error_.ToString());
  }
  {
    MutexLock lock(&state_mu_);
    last_sequence_[request.client_id] = batch.sequence();
  }
  inserted_transitions_ += static_cast<uint64_t>(count);
  inserted_env_steps_ += logged.env_steps;
  if (logged.newest_policy_version > newest_policy_version_.load()) {
    newest_policy_version_.store(logged.newest_policy_version);
  }
  pending_keys_.clear();
  Hold(request, std::move(reply));
}

void ReplayServer::MaybeCheckpoint(bool force) {
  if (!options_.checkpoints) return;
  const Clock::time_point now = Clock::now();
  if (!force && now < next_checkpoint_) return;
  next_checkpoint_ = now + std::chrono::seconds(config_.replay().checkpoint_every_s());
  const TableStats stats = table_->stats();
  if (!force && stats.inserts == checkpointed_inserts_ && stats.samples == checkpointed_samples_)
    return;
  CommitHeldReplies();
  WaitCommitterIdle();  // no sync in flight while the segment changes
  ReplayCheckpoint checkpoint = TakeCheckpoint();
  if (log_ && log_error_.ok()) {
    // Every batch logged so far is in this checkpoint; the log goes on in a new segment.
    StatusOr<uint64_t> segment = log_->Rotate();
    if (!segment.ok()) {
      log_error_ = segment.status();
      spdlog::error("the insert log failed; refusing inserts from now on: {}",
                    log_error_.ToString());
    } else {
      checkpoint.log_segment = *segment;
    }
  }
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
    MutexLock lock(&state_mu_);
    c.last_sequence = last_sequence_;
    c.env = env_;
  }
  c.inserted_transitions = inserted_transitions_.load();
  c.inserted_env_steps = inserted_env_steps_.load();
  c.duplicates_dropped = duplicates_dropped_.load();
  c.max_priority = max_priority_;
  c.log_segment = log_ ? log_->segment() : 0;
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
  if (checkpoint.log_segment > 0) {
    // The checkpoint on disk holds every batch of the older segments.
    StatusOr<int> deleted = DeleteInsertLogSegmentsBefore(LogDir(), checkpoint.log_segment);
    if (!deleted.ok())
      spdlog::warn("cannot delete old insert log segments: {}", deleted.status().ToString());
  }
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

void ReplayServer::HandleSample(Request& request) {
  const proto::SampleRequest& sample = request.message.sample_request();
  // The slot and the bytes come back just before the reply leaves for the I/O thread.
  auto answer = [&](const proto::Message& reply) {
    request.slot.Release();
    request.bytes.Release();
    SendReply(*sample_push_, request.identity, reply);
  };
  const std::optional<proto::EnvSpec> spec = env_spec();
  if (!spec) {
    answer(net::MakeError("the replay has no env spec yet", "internal", 0, sample.request_id()));
    return;
  }
  // Blocks on the rate limiter; Stop() closes the table to release it.
  StatusOr<std::vector<SampledItem>> items = table_->Sample(sample.batch_size(), kNoDeadline);
  if (!items.ok()) {
    if (items.status().code() != StatusCode::kCancelled) {
      answer(net::MakeError(items.status().message(), "internal", 0, sample.request_id()));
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
  // Items' discounts (0: one-step); sent only when one has a discount, with gamma for the rest.
  std::vector<float> discounts(static_cast<size_t>(n), 0.0f);
  bool any_discount = false;
  for (int i = 0; i < n; ++i) {
    const SampledItem& item = (*items)[static_cast<size_t>(i)];
    float& discount = discounts[static_cast<size_t>(i)];
    if (Status s = DecodeTransitionInto(*item.payload, *spec, i, b, &discount); !s.ok()) {
      spdlog::error("item {} is corrupt: {}", item.key, s.ToString());
      answer(
          net::MakeError("replay item " + std::to_string(item.key) + " is corrupt: " + s.message(),
                         "internal", 0, sample.request_id()));
      return;
    }
    any_discount |= discount != 0.0f;
    b->add_key(item.key);
    b->add_probability(item.probability);
    staleness +=
        static_cast<double>(sample.policy_version()) - static_cast<double>(b->policy_version(i));
  }
  if (any_discount) {
    const float gamma = config_.train().agent().gamma();
    b->mutable_discount()->Reserve(n);
    for (float d : discounts) b->add_discount(d != 0.0f ? d : gamma);
  }
  b->set_table_size(n > 0 ? static_cast<uint64_t>(items->back().table_size) : 0);
  b->set_inserted_transitions(inserted_transitions_.load());
  b->set_inserted_env_steps(inserted_env_steps_.load());
  sampled_transitions_ += static_cast<uint64_t>(n);
  {
    MutexLock lock(&state_mu_);
    staleness_sum_ += staleness;
    staleness_count_ += static_cast<uint64_t>(n);
  }
  answer(reply);
}

}  // namespace spirl::replay
