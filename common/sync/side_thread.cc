#include "common/sync/side_thread.h"

namespace spirl {

SideThread::SideThread() : thread_([this] { Loop(); }) {}

SideThread::~SideThread() {
  {
    MutexLock lock(&mu_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void SideThread::Run(const std::function<void()>& side, const std::function<void()>& main) {
  {
    MutexLock lock(&mu_);
    task_ = &side;
  }
  wake_.notify_one();
  main();
  MutexLock lock(&mu_);
  while (task_ != nullptr) lock.Wait(&done_);
}

void SideThread::Loop() {
  MutexLock lock(&mu_);
  while (true) {
    while (task_ == nullptr && !stop_) lock.Wait(&wake_);
    if (task_ == nullptr) return;  // stop_ with nothing in flight
    const std::function<void()>* task = task_;
    lock.Unlock();
    (*task)();
    lock.Lock();
    task_ = nullptr;
    done_.notify_one();
  }
}

void RunPair(SideThread* thread, const std::function<void()>& side,
             const std::function<void()>& main) {
  if (thread == nullptr) {
    side();
    main();
    return;
  }
  thread->Run(side, main);
}

}  // namespace spirl
