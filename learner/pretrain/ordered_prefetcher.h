#pragma once
// OrderedPrefetcher: one background thread makes items 0, 1, 2, ... with `make(index)` into
// a bounded queue while the caller consumes them in order; since each item depends only on
// its index, results are the same with or without prefetching.
// batch assembly thread -> bounded queue (capacity) -> Next() on the training thread.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <thread>

#include "common/sync/mutex.h"

namespace spirl::learner {

// Owns its thread; the destructor stops and joins it. Next() is for one consumer thread.
template <typename T>
class OrderedPrefetcher {
 public:
  OrderedPrefetcher(std::function<T(int64_t)> make, int64_t first_index, int capacity,
                    bool use_thread)
      : make_(std::move(make)),
        next_make_(first_index),
        next_take_(first_index),
        capacity_(capacity) {
    if (use_thread) thread_ = std::thread([this] { Loop(); });
  }
  OrderedPrefetcher(const OrderedPrefetcher&) = delete;
  OrderedPrefetcher& operator=(const OrderedPrefetcher&) = delete;
  ~OrderedPrefetcher() SPIRL_EXCLUDES(mu_) {
    {
      MutexLock lock(&mu_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

  // The item for the next index.
  T Next() SPIRL_EXCLUDES(mu_) {
    if (!thread_.joinable()) return make_(next_take_++);
    MutexLock lock(&mu_);
    while (queue_.empty()) lock.Wait(&cv_);
    T item = std::move(queue_.front());
    queue_.pop_front();
    ++next_take_;
    cv_.notify_all();
    return item;
  }

 private:
  void Loop() SPIRL_EXCLUDES(mu_) {
    while (true) {
      int64_t index;
      {
        MutexLock lock(&mu_);
        while (!stop_ && static_cast<int>(queue_.size()) >= capacity_) lock.Wait(&cv_);
        if (stop_) return;
        index = next_make_++;
      }
      T item = make_(index);
      {
        MutexLock lock(&mu_);
        queue_.push_back(std::move(item));
      }
      cv_.notify_all();
    }
  }

  std::function<T(int64_t)> make_;
  int64_t next_make_;
  int64_t next_take_;
  int capacity_;
  Mutex mu_;
  std::condition_variable cv_;
  std::deque<T> queue_ SPIRL_GUARDED_BY(mu_);
  bool stop_ SPIRL_GUARDED_BY(mu_) = false;
  std::thread thread_;
};

}  // namespace spirl::learner
