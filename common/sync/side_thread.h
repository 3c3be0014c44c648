#pragma once
// SideThread: one persistent worker that runs a task beside its owner. Run(side, main) runs
// `side` on the worker and `main` on the calling thread and returns when both are done: for
// work that splits into two independent halves (the two critics of a SAC update), without a
// thread start per call. RunPair does the same with or without a side thread, so callers have
// one code path for 1 and 2 threads.
// Threading: Run is called by one thread at a time (the owner); tasks must not throw.

#include <condition_variable>
#include <functional>
#include <thread>

#include "common/sync/mutex.h"

namespace spirl {

class SideThread {
 public:
  SideThread();
  ~SideThread();  // finishes the task in flight (none between Runs), then joins
  SideThread(const SideThread&) = delete;
  SideThread& operator=(const SideThread&) = delete;

  void Run(const std::function<void()>& side, const std::function<void()>& main);

 private:
  void Loop();

  Mutex mu_;
  std::condition_variable wake_, done_;
  const std::function<void()>* task_ SPIRL_GUARDED_BY(mu_) = nullptr;
  bool stop_ SPIRL_GUARDED_BY(mu_) = false;
  std::thread thread_;
};

// `side` on `thread` beside `main` on the caller, or both on the caller (side first) when
// `thread` is null.
void RunPair(SideThread* thread, const std::function<void()>& side,
             const std::function<void()>& main);

}  // namespace spirl
