#pragma once
// RateLimiter: Reverb's samples-per-insert limiter. It keeps the number of sampled items
// close to samples_per_insert times the number of inserted items, so a learner and its
// actors keep a fixed replay ratio however fast each runs, and it stops sampling until the
// table holds min_size_to_sample items. The exact rule, with diff = inserts * spi - samples
// (inserts counts every item ever inserted, evicted ones included; samples counts every item
// ever drawn; size is inserts minus deletes):
//   CanInsert(n): size + n <= min_size_to_sample            (filling up: always allowed)
//                 or (inserts + n) * spi - samples <= max_diff
//   CanSample(n): size >= min_size_to_sample
//                 and inserts * spi - (samples + n) >= min_diff
// SampleToInsertRatio(spi, min_size, error_buffer) centres the window on the diff at the
// moment the table first holds min_size items: [spi * min_size - error_buffer,
// spi * min_size + error_buffer]. MinSize(n) only waits for n items (an unbounded window).

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <string>

#include "common/status.h"
#include "common/sync/mutex.h"

namespace spirl::replay {

using Clock = std::chrono::steady_clock;
using Deadline = Clock::time_point;
// Waits that never time out.
inline constexpr Deadline kNoDeadline = Deadline::max();

struct RateLimiterOptions {
  double samples_per_insert = 1.0;
  int64_t min_size_to_sample = 1;
  double min_diff = -1.0e300;
  double max_diff = 1.0e300;

  // Sampling starts at `min_size` items; no ratio is enforced after that.
  static RateLimiterOptions MinSize(int64_t min_size);
  // Keeps samples within +-error_buffer of spi * inserts (offset by the filling-up phase).
  static RateLimiterOptions SampleToInsertRatio(double samples_per_insert, int64_t min_size,
                                                double error_buffer);

  // Errors (InvalidArgument): samples_per_insert not finite and > 0; min_size_to_sample < 1;
  // min_diff > max_diff; or a window narrower than samples_per_insert + 1, in which inserts
  // and one-item samples could block each other forever (for SampleToInsertRatio: an
  // error_buffer below (spi + 1) / 2).
  Status Validate() const;
};

// Threading: not thread-safe by itself; every method must be called with the owning table's
// mutex held. Await* take that mutex's lock and release it while they wait.
class RateLimiter {
 public:
  // options.Validate() must be OK (checked).
  explicit RateLimiter(const RateLimiterOptions& options);
  RateLimiter(const RateLimiter&) = delete;
  RateLimiter& operator=(const RateLimiter&) = delete;

  bool CanInsert(int64_t num_inserts = 1) const;
  bool CanSample(int64_t num_samples = 1) const;
  // The largest n <= limit with CanSample(n) (0 when none): how much of a batch a table can
  // draw in one step.
  int64_t MaxSamplesNow(int64_t limit) const;

  // Bookkeeping (callers check Can* first); each wakes the waiters it may unblock.
  void Insert(int64_t num_inserts = 1);  // items added to the table
  void Sample(int64_t num_samples = 1);  // items drawn from the table
  void Delete(int64_t num_deletes = 1);  // items removed from the table (evictions)

  // Block, releasing `lock` (on the table's mutex) while waiting, until Can*(n) holds.
  // Errors: Cancelled once Cancel() was called (also for waiters already blocked);
  // Unavailable when `deadline` passes first (a deadline in the past makes it a try).
  Status AwaitCanInsert(MutexLock& lock, Deadline deadline, int64_t num_inserts = 1);
  Status AwaitCanSample(MutexLock& lock, Deadline deadline, int64_t num_samples = 1);

  // Sets the counters (restoring a checkpoint); 0 <= deletes <= inserts, samples >= 0 (checked).
  void RestoreCounters(int64_t inserts, int64_t samples, int64_t deletes);

  // Permanently cancels: wakes every waiter, and every later Await* returns Cancelled.
  void Cancel();
  bool cancelled() const { return cancelled_; }

  int64_t inserts() const { return inserts_; }
  int64_t samples() const { return samples_; }
  int64_t deletes() const { return deletes_; }
  int64_t size() const { return inserts_ - deletes_; }
  // Callers blocked in AwaitCanInsert / AwaitCanSample right now.
  int64_t waiting_inserts() const { return waiting_inserts_; }
  int64_t waiting_samples() const { return waiting_samples_; }
  double diff() const;  // inserts * spi - samples
  const RateLimiterOptions& options() const { return options_; }
  std::string DebugString() const;

 private:
  template <typename Ready>
  Status Await(MutexLock& lock, Deadline deadline, std::condition_variable& cv, int64_t* waiting,
               Ready ready, const char* verb, int64_t count);

  RateLimiterOptions options_;
  int64_t inserts_ = 0;
  int64_t samples_ = 0;
  int64_t deletes_ = 0;
  int64_t waiting_inserts_ = 0;
  int64_t waiting_samples_ = 0;
  bool cancelled_ = false;
  std::condition_variable can_insert_cv_;
  std::condition_variable can_sample_cv_;
};

}  // namespace spirl::replay
