#pragma once
// ConfigErrors: collects every "field.path: what is wrong" of one config so that Validate()
// functions report all problems at once, as one InvalidArgument status.
//
// Pattern for a config's validation (fills defaults, then checks):
//   void ValidateFooConfig(proto::FooConfig* c, ConfigErrors errors) {
//     if (c->batch_size() == 0) c->set_batch_size(256);
//     errors.RequireInRange("learning_rate", c->learning_rate(), 1e-6, 1.0);
//     ValidateRunConfig(c->mutable_run(), errors.Nested("run"));
//   }
//   Status ValidateFooConfig(proto::FooConfig* c) {
//     ConfigErrors errors;
//     ValidateFooConfig(c, errors);
//     return errors.ToStatus();
//   }

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "common/status.h"

namespace spirl::config {

// A cheap handle on a shared error list: copies and Nested() views append to the same list.
class ConfigErrors {
 public:
  ConfigErrors();

  // A view whose fields are prefixed with "<field>." (e.g. Nested("run") reports "run.seed").
  ConfigErrors Nested(std::string_view field) const;

  // Records "<prefix><field>: <what>".
  void Add(std::string_view field, std::string_view what) const;

  // Each check records an error and returns false when the value is not acceptable.
  bool RequireNonEmpty(std::string_view field, std::string_view value) const;
  bool RequireOneOf(std::string_view field, std::string_view value,
                    std::initializer_list<std::string_view> choices) const;
  template <typename T>
  bool RequirePositive(std::string_view field, T value) const {
    if (value > T{0}) return true;
    Add(field, "must be > 0, got " + FormatNumber(value));
    return false;
  }
  // Inclusive range [lo, hi]; NaN is never in range.
  template <typename T>
  bool RequireInRange(std::string_view field, T value, T lo, T hi) const {
    if (value >= lo && value <= hi) return true;
    Add(field, "must be in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "], got " +
                   FormatNumber(value));
    return false;
  }

  bool ok() const { return errors_->empty(); }
  const std::vector<std::string>& errors() const { return *errors_; }

  // OK when nothing was recorded, else InvalidArgument "invalid config: e1; e2; ...".
  Status ToStatus() const;

  template <typename T>
  static std::string FormatNumber(T value) {
    if constexpr (std::is_floating_point_v<T>) {
      return FormatDouble(static_cast<double>(value));
    } else if constexpr (std::is_signed_v<T>) {
      return std::to_string(static_cast<int64_t>(value));
    } else {
      return std::to_string(static_cast<uint64_t>(value));
    }
  }

 private:
  ConfigErrors(std::shared_ptr<std::vector<std::string>> errors, std::string prefix)
      : errors_(std::move(errors)), prefix_(std::move(prefix)) {}
  static std::string FormatDouble(double value);

  std::shared_ptr<std::vector<std::string>> errors_;
  std::string prefix_;
};

}  // namespace spirl::config
