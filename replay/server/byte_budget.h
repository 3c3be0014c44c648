#pragma once
// ByteBudget: the bytes of messages the replay holds queued or in flight, bounded by a
// limit. TryReserve hands out a Reservation (move-only) that gives its bytes back when it is
// released or destroyed, so a request's bytes are returned however its handling ends.
// RequestSlots: the same for a count, one per session (the insert credit window, the
// sample requests one learner connection may have queued).
// Threading: thread-safe (atomics); reservations may be released on any thread.

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>

namespace spirl::replay {

class ByteBudget {
 public:
  explicit ByteBudget(int64_t limit) : limit_(limit) {}
  ByteBudget(const ByteBudget&) = delete;
  ByteBudget& operator=(const ByteBudget&) = delete;

  class Reservation {
   public:
    Reservation() = default;
    Reservation(Reservation&& other) noexcept
        : budget_(std::exchange(other.budget_, nullptr)), bytes_(std::exchange(other.bytes_, 0)) {}
    Reservation& operator=(Reservation&& other) noexcept {
      if (this != &other) {
        Release();
        budget_ = std::exchange(other.budget_, nullptr);
        bytes_ = std::exchange(other.bytes_, 0);
      }
      return *this;
    }
    ~Reservation() { Release(); }
    void Release() {
      if (budget_ != nullptr) budget_->used_.fetch_sub(bytes_);
      budget_ = nullptr;
      bytes_ = 0;
    }
    int64_t bytes() const { return bytes_; }

   private:
    friend class ByteBudget;
    Reservation(ByteBudget* budget, int64_t bytes) : budget_(budget), bytes_(bytes) {}
    ByteBudget* budget_ = nullptr;
    int64_t bytes_ = 0;
  };

  // A reservation of `bytes` when used + bytes stays within the limit; nullopt otherwise.
  std::optional<Reservation> TryReserve(int64_t bytes) {
    int64_t used = used_.load();
    do {
      if (bytes > limit_ - used) return std::nullopt;
    } while (!used_.compare_exchange_weak(used, used + bytes));
    int64_t peak = peak_.load();
    while (used + bytes > peak && !peak_.compare_exchange_weak(peak, used + bytes)) {
    }
    return Reservation(this, bytes);
  }

  // Adds `more` bytes to *reservation (which may be empty) when they fit; false otherwise.
  bool TryGrow(Reservation* reservation, int64_t more) {
    std::optional<Reservation> extra = TryReserve(more);
    if (!extra) return false;
    if (reservation->budget_ == nullptr) {
      *reservation = std::move(*extra);
    } else {
      reservation->bytes_ += std::exchange(extra->bytes_, 0);
      extra->budget_ = nullptr;
    }
    return true;
  }

  int64_t limit() const { return limit_; }
  int64_t used() const { return used_.load(); }
  int64_t peak() const { return peak_.load(); }  // highest use since construction

 private:
  const int64_t limit_;
  std::atomic<int64_t> used_{0};
  std::atomic<int64_t> peak_{0};
};

// A per-session count of requests queued or being handled, at most `limit`.
class RequestSlots {
  struct State {
    explicit State(int l) : limit(l) {}
    const int limit;
    std::atomic<int> used{0};
  };

 public:
  explicit RequestSlots(int limit) : state_(std::make_shared<State>(limit)) {}

  class Slot {
   public:
    Slot() = default;
    Slot(Slot&& other) noexcept : state_(std::move(other.state_)) {}
    Slot& operator=(Slot&& other) noexcept {
      if (this != &other) {
        Release();
        state_ = std::move(other.state_);
      }
      return *this;
    }
    ~Slot() { Release(); }
    void Release() {
      if (state_) state_->used.fetch_sub(1);
      state_.reset();
    }

   private:
    friend class RequestSlots;
    explicit Slot(std::shared_ptr<State> state) : state_(std::move(state)) {}
    std::shared_ptr<State> state_;
  };

  // A slot when fewer than `limit` are taken; nullopt otherwise. A slot outlives the session
  // that handed it out (it shares the count).
  std::optional<Slot> TryTake() {
    int used = state_->used.load();
    do {
      if (used >= state_->limit) return std::nullopt;
    } while (!state_->used.compare_exchange_weak(used, used + 1));
    return Slot(state_);
  }
  int used() const { return state_->used.load(); }
  int limit() const { return state_->limit; }

 private:
  std::shared_ptr<State> state_;
};

}  // namespace spirl::replay
