#include "replay/table/rate_limiter.h"

#include <cmath>
#include <sstream>

namespace spirl::replay {
namespace {

std::string WaitMessage(const char* what, const char* verb, int64_t count) {
  return std::string("rate limiter ") + what + " " + verb + " " + std::to_string(count) +
         " item(s)";
}

}  // namespace

RateLimiterOptions RateLimiterOptions::MinSize(int64_t min_size) {
  RateLimiterOptions options;
  options.samples_per_insert = 1.0;
  options.min_size_to_sample = min_size;
  return options;
}

RateLimiterOptions RateLimiterOptions::SampleToInsertRatio(double samples_per_insert,
                                                           int64_t min_size, double error_buffer) {
  RateLimiterOptions options;
  options.samples_per_insert = samples_per_insert;
  options.min_size_to_sample = min_size;
  const double offset = samples_per_insert * static_cast<double>(min_size);
  options.min_diff = offset - error_buffer;
  options.max_diff = offset + error_buffer;
  return options;
}

Status RateLimiterOptions::Validate() const {
  if (!std::isfinite(samples_per_insert) || samples_per_insert <= 0.0) {
    return InvalidArgumentError("rate limiter: samples_per_insert must be finite and > 0, got " +
                                std::to_string(samples_per_insert));
  }
  if (min_size_to_sample < 1) {
    return InvalidArgumentError("rate limiter: min_size_to_sample must be >= 1, got " +
                                std::to_string(min_size_to_sample));
  }
  if (std::isnan(min_diff) || std::isnan(max_diff) || min_diff > max_diff) {
    return InvalidArgumentError("rate limiter: min_diff (" + std::to_string(min_diff) +
                                ") must be <= max_diff (" + std::to_string(max_diff) + ")");
  }
  if (max_diff - min_diff < samples_per_insert + 1.0) {
    return InvalidArgumentError(
        "rate limiter: the window max_diff - min_diff = " + std::to_string(max_diff - min_diff) +
        " must be >= samples_per_insert + 1 = " + std::to_string(samples_per_insert + 1.0) +
        ", else inserts and samples can block each other forever (raise the error buffer)");
  }
  return OkStatus();
}

RateLimiter::RateLimiter(const RateLimiterOptions& options) : options_(options) {
  const Status status = options_.Validate();
  SPIRL_CHECK(status.ok(), status.ToString());
}

double RateLimiter::diff() const {
  return static_cast<double>(inserts_) * options_.samples_per_insert -
         static_cast<double>(samples_);
}

bool RateLimiter::CanInsert(int64_t num_inserts) const {
  if (size() + num_inserts <= options_.min_size_to_sample) return true;
  const double next = static_cast<double>(inserts_ + num_inserts) * options_.samples_per_insert -
                      static_cast<double>(samples_);
  return next <= options_.max_diff;
}

bool RateLimiter::CanSample(int64_t num_samples) const {
  if (size() < options_.min_size_to_sample) return false;
  const double next = static_cast<double>(inserts_) * options_.samples_per_insert -
                      static_cast<double>(samples_ + num_samples);
  return next >= options_.min_diff;
}

int64_t RateLimiter::MaxSamplesNow(int64_t limit) const {
  if (limit <= 0 || !CanSample(1)) return 0;
  if (CanSample(limit)) return limit;
  // Here diff - min_diff < limit, so the estimate is small; settle rounding at the boundary
  // against the exact rule.
  int64_t n = static_cast<int64_t>(std::floor(diff() - options_.min_diff));
  if (n < 1) n = 1;
  if (n > limit) n = limit;
  while (n > 1 && !CanSample(n)) --n;
  while (n < limit && CanSample(n + 1)) ++n;
  return n;
}

void RateLimiter::Insert(int64_t num_inserts) {
  SPIRL_CHECK(num_inserts >= 0, "RateLimiter::Insert count must be >= 0");
  inserts_ += num_inserts;
  can_sample_cv_.notify_all();
}

void RateLimiter::Sample(int64_t num_samples) {
  SPIRL_CHECK(num_samples >= 0, "RateLimiter::Sample count must be >= 0");
  samples_ += num_samples;
  can_insert_cv_.notify_all();
}

void RateLimiter::Delete(int64_t num_deletes) {
  SPIRL_CHECK(num_deletes >= 0 && num_deletes <= size(), "RateLimiter::Delete count out of range");
  deletes_ += num_deletes;
  can_insert_cv_.notify_all();  // a smaller size can reopen the filling-up phase
}

void RateLimiter::RestoreCounters(int64_t inserts, int64_t samples, int64_t deletes) {
  SPIRL_CHECK(inserts >= 0 && samples >= 0 && deletes >= 0 && deletes <= inserts,
              "RateLimiter::RestoreCounters needs 0 <= deletes <= inserts and samples >= 0");
  inserts_ = inserts;
  samples_ = samples;
  deletes_ = deletes;
  can_insert_cv_.notify_all();
  can_sample_cv_.notify_all();
}

void RateLimiter::Cancel() {
  cancelled_ = true;
  can_insert_cv_.notify_all();
  can_sample_cv_.notify_all();
}

template <typename Ready>
Status RateLimiter::Await(MutexLock& lock, Deadline deadline, std::condition_variable& cv,
                          int64_t* waiting, Ready ready, const char* verb, int64_t count) {
  while (true) {
    if (cancelled_) return CancelledError(WaitMessage("cancelled while waiting to", verb, count));
    if (ready()) return OkStatus();
    ++*waiting;
    bool timed_out = false;
    if (deadline == kNoDeadline) {
      lock.Wait(&cv);
    } else {
      timed_out = !lock.WaitUntil(&cv, deadline);
    }
    --*waiting;
    if (timed_out) {
      if (cancelled_) return CancelledError(WaitMessage("cancelled while waiting to", verb, count));
      if (ready()) return OkStatus();
      return UnavailableError(WaitMessage("deadline passed while waiting to", verb, count) + " (" +
                              DebugString() + ")");
    }
  }
}

Status RateLimiter::AwaitCanInsert(MutexLock& lock, Deadline deadline, int64_t num_inserts) {
  return Await(
      lock, deadline, can_insert_cv_, &waiting_inserts_, [&] { return CanInsert(num_inserts); },
      "insert", num_inserts);
}

Status RateLimiter::AwaitCanSample(MutexLock& lock, Deadline deadline, int64_t num_samples) {
  return Await(
      lock, deadline, can_sample_cv_, &waiting_samples_, [&] { return CanSample(num_samples); },
      "sample", num_samples);
}

std::string RateLimiter::DebugString() const {
  std::ostringstream out;
  out << "size=" << size() << " min_size_to_sample=" << options_.min_size_to_sample
      << " inserts=" << inserts_ << " samples=" << samples_
      << " samples_per_insert=" << options_.samples_per_insert << " diff=" << diff() << " window=["
      << options_.min_diff << ", " << options_.max_diff << "]";
  if (cancelled_) out << " cancelled";
  return out.str();
}

}  // namespace spirl::replay
