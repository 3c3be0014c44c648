#pragma once
// Table: the replay table, composed as in Reverb. Items (an opaque payload, e.g. a
// serialised transition, plus a priority) are stored under keys the table assigns,
// 1, 2, 3, ...; a sampler selector chooses what Sample returns, a remover selector chooses
// what is evicted when the table is at capacity, and a rate limiter gates inserts and samples.
// Data flow: Insert -> [rate limiter] -> evict via remover if full -> items + both selectors;
// Sample -> [rate limiter] -> sampler -> shared payloads.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/nn/random.h"
#include "common/status.h"
#include "common/sync/mutex.h"
#include "replay/table/item_selector.h"
#include "replay/table/rate_limiter.h"
#include "replay/table/table_snapshot.h"

namespace spirl::replay {

struct TableOptions {
  std::string name = "replay";
  int64_t capacity = 0;  // items; the remover evicts beyond it
  RateLimiterOptions rate_limiter;
  uint64_t seed = 0;  // the sampler's random stream

  // Errors (InvalidArgument): capacity < 1; an invalid rate limiter; capacity below
  // min_size_to_sample (sampling could never start).
  Status Validate() const;
};

// One drawn item. The payload is shared with the table (immutable), so sampling copies no
// bytes under the lock.
struct SampledItem {
  Key key = 0;
  std::shared_ptr<const std::string> payload;
  double probability = 0.0;  // the chance this key had in its draw (importance weights)
  int64_t table_size = 0;    // items in the table at the draw
  double priority = 0.0;
  int64_t times_sampled = 0;  // including this draw
};

struct KeyPriority {
  Key key = 0;
  double priority = 0.0;
};

struct TableStats {
  int64_t size = 0;
  int64_t capacity = 0;
  int64_t inserts = 0;          // items ever inserted
  int64_t samples = 0;          // items ever drawn
  int64_t evictions = 0;        // items removed to make room
  int64_t updates = 0;          // priorities changed
  int64_t waiting_inserts = 0;  // Insert calls blocked on the rate limiter now
  int64_t waiting_samples = 0;  // Sample calls blocked on the rate limiter now
};

// Threading: thread-safe; every public method may be called from any thread, and Insert and
// Sample block (releasing the lock) until the rate limiter allows them or their deadline
// passes. Close() releases blocked callers; destroy only after every call has returned.
class Table {
 public:
  // Errors: options.Validate()'s.
  static StatusOr<std::unique_ptr<Table>> Create(TableOptions options,
                                                 std::unique_ptr<ItemSelector> sampler,
                                                 std::unique_ptr<ItemSelector> remover);
  Table(const Table&) = delete;
  Table& operator=(const Table&) = delete;

  // Stores `payload` under the next key and returns the key, first evicting the remover's
  // choice when the table is full. Errors: InvalidArgument for a negative, NaN or infinite
  // priority (or one the sampler cannot weigh); Unavailable when the rate limiter still
  // forbids the insert at `deadline`; Cancelled once the table is closed.
  StatusOr<Key> Insert(std::string payload, double priority, Deadline deadline) SPIRL_EXCLUDES(mu_);

  // Inserts payloads[keys->size()], payloads[keys->size() + 1], ... under one lock, waiting
  // on the rate limiter item by item (releasing the lock only while waiting), and appends
  // each new key to *keys, so a caller resumes an interrupted batch by calling again with the
  // same `keys`. Returns OK once every payload is stored. Errors: as Insert (Unavailable at
  // `deadline`, Cancelled once closed); items stored before the error stay stored and keyed.
  Status InsertBatch(std::span<const std::shared_ptr<const std::string>> payloads, double priority,
                     Deadline deadline, std::vector<Key>* keys) SPIRL_EXCLUDES(mu_);

  // Draws `num_items` items (with replacement) from the sampler, waiting on the rate
  // limiter item by item so inserts can interleave. Errors: InvalidArgument for
  // num_items < 1; Unavailable when the whole batch is not drawn by `deadline`; Cancelled
  // once the table is closed. On an error the items drawn so far are dropped but stay
  // counted as samples (they consumed the samples-per-insert budget).
  StatusOr<std::vector<SampledItem>> Sample(int64_t num_items, Deadline deadline)
      SPIRL_EXCLUDES(mu_);

  // Sets new priorities; keys no longer in the table (evicted since they were sampled) are
  // skipped. Returns how many were applied. Errors: InvalidArgument for a bad priority
  // (nothing is applied); Cancelled once the table is closed.
  StatusOr<int64_t> UpdatePriorities(std::span<const KeyPriority> updates) SPIRL_EXCLUDES(mu_);

  // Closes the table for good: blocked and later Insert/Sample/UpdatePriorities return
  // Cancelled. Idempotent.
  void Close() SPIRL_EXCLUDES(mu_);

  // Copies the contents and counters under the lock (O(size) pointer copies; inserts and
  // samples wait only for that copy).
  TableSnapshot Snapshot() const SPIRL_EXCLUDES(mu_);
  // Loads a snapshot into a table that has had no inserts, keeping the keys, priorities and
  // counters, so the rate limiter resumes where it was. Errors: FailedPrecondition if the
  // table has been used; InvalidArgument if the snapshot holds more items than the capacity,
  // keys that are not ascending or not below next_key, bad priorities, or counters that
  // contradict its items; Cancelled once closed. On error the table stays empty.
  Status Restore(const TableSnapshot& snapshot) SPIRL_EXCLUDES(mu_);

  bool closed() const SPIRL_EXCLUDES(mu_);
  int64_t size() const SPIRL_EXCLUDES(mu_);
  TableStats stats() const SPIRL_EXCLUDES(mu_);
  const std::string& name() const { return options_.name; }
  std::string DebugString() const SPIRL_EXCLUDES(mu_);

 private:
  struct Item {
    std::shared_ptr<const std::string> payload;
    double priority = 0.0;
    int64_t times_sampled = 0;
  };

  Table(TableOptions options, std::unique_ptr<ItemSelector> sampler,
        std::unique_ptr<ItemSelector> remover);

  StatusOr<Key> InsertLocked(std::shared_ptr<const std::string> payload, double priority)
      SPIRL_REQUIRES(mu_);
  void EvictLocked() SPIRL_REQUIRES(mu_);
  void DeleteLocked(Key key) SPIRL_REQUIRES(mu_);
  void SampleLocked(int64_t count, std::vector<SampledItem>* out) SPIRL_REQUIRES(mu_);
  Status ClosedErrorLocked() const SPIRL_REQUIRES(mu_);
  // `status` with the table's name as context (built only for errors).
  Status Named(const Status& status) const;

  const TableOptions options_;
  // Guards everything below; the rate limiter's condition variables wait on it.
  mutable Mutex mu_;
  const std::unique_ptr<ItemSelector> sampler_ SPIRL_PT_GUARDED_BY(mu_);
  const std::unique_ptr<ItemSelector> remover_ SPIRL_PT_GUARDED_BY(mu_);
  RateLimiter rate_limiter_ SPIRL_GUARDED_BY(mu_);
  nn::Rng rng_ SPIRL_GUARDED_BY(mu_);
  std::unordered_map<Key, Item> items_ SPIRL_GUARDED_BY(mu_);
  Key next_key_ SPIRL_GUARDED_BY(mu_) = 1;
  bool closed_ SPIRL_GUARDED_BY(mu_) = false;
  TableStats stats_ SPIRL_GUARDED_BY(mu_);
};

}  // namespace spirl::replay
