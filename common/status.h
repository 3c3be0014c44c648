#pragma once
// Status and StatusOr: the error type for recoverable failures. Functions that can fail on
// bad input (files, configs, network messages) return one of these; programmer errors are
// SPIRL_CHECKs that abort. No exceptions cross module boundaries.

#include <cstdlib>
#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace spirl {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,     // malformed input: config, file contents, message, dimensions
  kNotFound,            // a file, field or name that does not exist
  kDataLoss,            // corrupt or truncated data (checksums, short reads)
  kFailedPrecondition,  // the call is not valid in the current state
  kOutOfRange,          // end of stream, index past the end
  kUnavailable,         // a peer or resource is unreachable for now; retrying may help
  kResourceExhausted,   // capacity, credit or size limits exceeded
  kInternal,            // a broken invariant that is not the caller's fault
  kCancelled,           // the operation was stopped on request (shutdown)
};

const char* StatusCodeName(StatusCode code);

// A success marker or an error code with a human-readable message naming what was wrong.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  std::string ToString() const;

  // Returns a copy whose message is "context: message" (keeps the code).
  Status WithContext(const std::string& context) const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status OkStatus() { return Status(); }
inline Status InvalidArgumentError(std::string m) {
  return {StatusCode::kInvalidArgument, std::move(m)};
}
inline Status NotFoundError(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
inline Status DataLossError(std::string m) { return {StatusCode::kDataLoss, std::move(m)}; }
inline Status FailedPreconditionError(std::string m) {
  return {StatusCode::kFailedPrecondition, std::move(m)};
}
inline Status OutOfRangeError(std::string m) { return {StatusCode::kOutOfRange, std::move(m)}; }
inline Status UnavailableError(std::string m) { return {StatusCode::kUnavailable, std::move(m)}; }
inline Status ResourceExhaustedError(std::string m) {
  return {StatusCode::kResourceExhausted, std::move(m)};
}
inline Status InternalError(std::string m) { return {StatusCode::kInternal, std::move(m)}; }
inline Status CancelledError(std::string m) { return {StatusCode::kCancelled, std::move(m)}; }

[[noreturn]] void CheckFailed(const char* file, int line, const char* condition,
                              const std::string& message);

// Either a value or a non-OK Status.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}         // NOLINT(google-explicit-constructor)
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT(google-explicit-constructor)
    if (status_.ok())
      CheckFailed(__FILE__, __LINE__, "!status.ok()", "StatusOr built from OK status");
  }

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  T& value() & {
    CheckOk();
    return *value_;
  }
  const T& value() const& {
    CheckOk();
    return *value_;
  }
  T&& value() && {
    CheckOk();
    return std::move(*value_);
  }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  void CheckOk() const {
    if (!status_.ok())
      CheckFailed(__FILE__, __LINE__, "ok()", "value() on error: " + status_.ToString());
  }
  Status status_;
  std::optional<T> value_;
};

}  // namespace spirl

// Aborts with a message when a programmer invariant does not hold (always on, also in Release).
#define SPIRL_CHECK(cond, ...)                                                              \
  do {                                                                                      \
    if (!(cond)) ::spirl::CheckFailed(__FILE__, __LINE__, #cond, std::string(__VA_ARGS__)); \
  } while (0)

#define SPIRL_CONCAT_INNER(a, b) a##b
#define SPIRL_CONCAT(a, b) SPIRL_CONCAT_INNER(a, b)

// Returns the Status from the enclosing function when it is not OK.
#define SPIRL_RETURN_IF_ERROR(expr)                \
  do {                                             \
    ::spirl::Status spirl_status_ = (expr);        \
    if (!spirl_status_.ok()) return spirl_status_; \
  } while (0)

// Declares `lhs` from a StatusOr expression, or returns its error.
#define SPIRL_ASSIGN_OR_RETURN(lhs, expr) \
  SPIRL_ASSIGN_OR_RETURN_IMPL(SPIRL_CONCAT(spirl_statusor_, __LINE__), lhs, expr)
#define SPIRL_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                                \
  if (!tmp.ok()) return tmp.status();               \
  lhs = std::move(tmp).value()
