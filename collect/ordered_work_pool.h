#pragma once
// Work items 0, 1, 2, ... computed on worker threads and handed to one consumer in index
// order, so what the consumer sees depends only on the work function, never on thread
// timing. Data flow: index k -> worker thread (claims k, computes its result) -> reorder
// buffer -> Next() on the consumer's thread. Workers run at most `window` items ahead of
// the consumer (bounding the buffer's memory) and claim no index at or above the limit.
// Threading: Next and RaiseLimit are called from one consumer thread; the pool owns its
// workers and joins them in its destructor.

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "common/sync/mutex.h"

namespace spirl::collect {

// The ordered parallel map behind the collectors (maze layouts, block-stacking and kitchen
// chunks of episodes).
template <typename Result>
class OrderedWorkPool {
 public:
  // One worker's job: the result of item `index`.
  using Work = std::function<Result(int64_t index)>;
  static constexpr int64_t kNoLimit = std::numeric_limits<int64_t>::max();

  // Starts `num_workers` threads; each calls make_work once, on its own thread (to own,
  // say, an environment), then runs the Work it returned on every index it claims.
  OrderedWorkPool(int num_workers, int64_t window, std::function<Work()> make_work,
                  int64_t limit = kNoLimit)
      : window_(window), make_work_(std::move(make_work)) {
    {
      MutexLock lock(&mutex_);  // no worker runs yet; the lock is for the analysis
      limit_ = limit;
    }
    for (int w = 0; w < num_workers; ++w) workers_.emplace_back([this] { WorkerLoop(); });
  }
  OrderedWorkPool(const OrderedWorkPool&) = delete;
  OrderedWorkPool& operator=(const OrderedWorkPool&) = delete;

  // Stops the workers (items being computed are finished and dropped) and joins them.
  ~OrderedWorkPool() {
    {
      MutexLock lock(&mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    for (std::thread& worker : workers_) worker.join();
  }

  // Blocks until item next_index() is done and returns it. The item must be below the
  // limit (else this waits forever).
  Result Next() SPIRL_EXCLUDES(mutex_) {
    std::optional<Result> result;
    {
      MutexLock lock(&mutex_);
      while (!(done_.count(next_drain_) > 0)) lock.Wait(&changed_);
      auto it = done_.find(next_drain_);
      result.emplace(std::move(it->second));
      done_.erase(it);
      ++next_drain_;
    }
    changed_.notify_all();
    return std::move(*result);
  }

  // The index the next Next() returns (the number of items taken so far).
  int64_t next_index() SPIRL_EXCLUDES(mutex_) {
    MutexLock lock(&mutex_);
    return next_drain_;
  }

  // Lets workers claim the indices below `limit` (a lower limit than the current is ignored).
  void RaiseLimit(int64_t limit) SPIRL_EXCLUDES(mutex_) {
    {
      MutexLock lock(&mutex_);
      if (limit > limit_) limit_ = limit;
    }
    changed_.notify_all();
  }

 private:
  void WorkerLoop() SPIRL_EXCLUDES(mutex_) {
    const Work work = make_work_();
    while (true) {
      int64_t index;
      {
        MutexLock lock(&mutex_);
        while (!(stop_ || (next_claim_ < next_drain_ + window_ && next_claim_ < limit_)))
          lock.Wait(&changed_);
        if (stop_) return;
        index = next_claim_++;
      }
      Result result = work(index);
      {
        MutexLock lock(&mutex_);
        done_.emplace(index, std::move(result));
      }
      changed_.notify_all();
    }
  }

  const int64_t window_;                   // set before the workers start, read-only after
  const std::function<Work()> make_work_;  // likewise
  Mutex mutex_;
  std::condition_variable changed_;                  // any of the guarded members below changed
  int64_t next_claim_ SPIRL_GUARDED_BY(mutex_) = 0;  // the next index a worker claims
  int64_t next_drain_ SPIRL_GUARDED_BY(mutex_) = 0;  // the next index Next() returns
  int64_t limit_ SPIRL_GUARDED_BY(mutex_) = kNoLimit;
  bool stop_ SPIRL_GUARDED_BY(mutex_) = false;
  std::map<int64_t, Result> done_ SPIRL_GUARDED_BY(mutex_);  // finished, not yet taken
  std::vector<std::thread> workers_;  // made in the constructor, joined in the destructor
};

}  // namespace spirl::collect
