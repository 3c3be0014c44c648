#pragma once
// A std::mutex the compiler can reason about: Mutex carries clang's capability attribute
// and MutexLock is the scoped lock (std::lock_guard / std::unique_lock are not annotated in
// libstdc++, so members guarded by a plain std::mutex cannot be checked). Waiting on a
// condition variable goes through MutexLock::Wait*, called in a loop that tests the
// condition itself, so the analysis sees every guarded read under the lock:
//   MutexLock lock(&mu_);
//   while (items_.empty() && !closed_) lock.Wait(&ready_);
// Threading: Mutex as std::mutex; a MutexLock belongs to the thread that made it.

#include <chrono>
#include <condition_variable>
#include <mutex>

#include "common/sync/thread_annotations.h"

namespace spirl {

// A non-recursive mutex (std::mutex) that thread-safety annotations can name.
class SPIRL_CAPABILITY("mutex") Mutex {
 public:
  Mutex() = default;
  Mutex(const Mutex&) = delete;
  Mutex& operator=(const Mutex&) = delete;

  void Lock() SPIRL_ACQUIRE() { mu_.lock(); }
  void Unlock() SPIRL_RELEASE() { mu_.unlock(); }

 private:
  friend class MutexLock;
  std::mutex mu_;
};

// Holds `mu` from construction to destruction; Unlock/Lock release and retake it in between.
class SPIRL_SCOPED_CAPABILITY MutexLock {
 public:
  explicit MutexLock(Mutex* mu) SPIRL_ACQUIRE(mu) : lock_(mu->mu_) {}
  ~MutexLock() SPIRL_RELEASE() {}
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;

  // Releases the mutex until Lock() (for work that must not hold it).
  void Unlock() SPIRL_RELEASE() { lock_.unlock(); }
  void Lock() SPIRL_ACQUIRE() { lock_.lock(); }
  // Whether the mutex is held now (false between Unlock and Lock).
  bool owns_lock() const { return lock_.owns_lock(); }

  // Blocks until notified (or spuriously woken); the mutex is held again on return.
  void Wait(std::condition_variable* cv) { cv->wait(lock_); }
  // As Wait, or until `timeout` has passed; false on timeout.
  template <class Rep, class Period>
  bool WaitFor(std::condition_variable* cv, std::chrono::duration<Rep, Period> timeout) {
    return cv->wait_for(lock_, timeout) == std::cv_status::no_timeout;
  }
  // As Wait, or until `deadline`; false once the deadline has passed.
  template <class Clock, class Duration>
  bool WaitUntil(std::condition_variable* cv, std::chrono::time_point<Clock, Duration> deadline) {
    return cv->wait_until(lock_, deadline) == std::cv_status::no_timeout;
  }

 private:
  std::unique_lock<std::mutex> lock_;
};

}  // namespace spirl
