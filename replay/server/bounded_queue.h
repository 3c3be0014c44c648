#pragma once
// BoundedQueue: a closable FIFO of at most `capacity` elements between threads. TryPush never
// blocks (the replay's I/O thread must not), Pop waits with a deadline, Close wakes everyone.
// Threading: thread-safe; any number of producers and consumers.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <optional>

#include "common/sync/mutex.h"

namespace spirl::replay {

template <typename T>
class BoundedQueue {
 public:
  explicit BoundedQueue(size_t capacity) : capacity_(capacity) {}
  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  // Appends unless full or closed; returns whether it did (on false `value` is untouched).
  bool TryPush(T& value) SPIRL_EXCLUDES(mu_) {
    {
      MutexLock lock(&mu_);
      if (closed_ || items_.size() >= capacity_) return false;
      items_.push_back(std::move(value));
    }
    not_empty_.notify_one();
    return true;
  }

  // The oldest element, waiting until `deadline`; nullopt on timeout or once closed and empty.
  std::optional<T> Pop(std::chrono::steady_clock::time_point deadline) SPIRL_EXCLUDES(mu_) {
    MutexLock lock(&mu_);
    while (!closed_ && items_.empty()) {
      if (!lock.WaitUntil(&not_empty_, deadline)) break;
    }
    if (items_.empty()) return std::nullopt;
    T value = std::move(items_.front());
    items_.pop_front();
    return value;
  }

  // Later pushes fail; Pop drains what is left, then returns nullopt at once.
  void Close() SPIRL_EXCLUDES(mu_) {
    {
      MutexLock lock(&mu_);
      closed_ = true;
    }
    not_empty_.notify_all();
  }

  size_t size() const SPIRL_EXCLUDES(mu_) {
    MutexLock lock(&mu_);
    return items_.size();
  }

 private:
  const size_t capacity_;
  mutable Mutex mu_;
  std::condition_variable not_empty_;
  std::deque<T> items_ SPIRL_GUARDED_BY(mu_);
  bool closed_ SPIRL_GUARDED_BY(mu_) = false;
};

}  // namespace spirl::replay
