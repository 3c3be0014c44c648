#include "common/io/counters.h"

#include <cmath>
#include <limits>
#include <unordered_map>
#include <unordered_set>

#include "common/io/tensor_io.h"

namespace spirl::io {
namespace {

constexpr int kLegacyLowBits = 24;
constexpr float kLegacyHalfLimit = static_cast<float>(int64_t{1} << kLegacyLowBits);  // 2^24

std::string Quoted(std::string_view name) {
  std::string quoted;
  quoted.reserve(name.size() + 2);
  quoted.append("\"").append(name).append("\"");
  return quoted;
}

Status CounterError(std::string_view name, const std::string& what) {
  return InvalidArgumentError("counter " + Quoted(name) + ": " + what);
}

Status CheckValue(const proto::Counter& c) {
  if (c.value() > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
    return CounterError(c.name(), "value " + std::to_string(c.value()) + " is above 2^63 - 1");
  }
  return OkStatus();
}

bool HasCounter(const proto::TensorSet& set, std::string_view name) {
  for (const proto::Counter& c : set.counters()) {
    if (c.name() == name) return true;
  }
  return false;
}

bool HasShape(const proto::Tensor& t, int64_t rows, int64_t cols) {
  return t.shape_size() == 2 && t.shape(0) == rows && t.shape(1) == cols &&
         t.data_size() == rows * cols;
}

}  // namespace

Status PackCounters(const std::vector<NamedCounter>& counters, proto::TensorSet* set) {
  std::unordered_set<std::string_view> names;
  for (const proto::Counter& c : set->counters()) names.insert(c.name());
  for (const NamedCounter& c : counters) {
    if (c.name.empty()) return InvalidArgumentError("PackCounters: empty counter name");
    if (c.value == nullptr) return CounterError(c.name, "null");
    if (*c.value < 0) return CounterError(c.name, "negative value " + std::to_string(*c.value));
    if (!names.insert(c.name).second) return CounterError(c.name, "duplicate name");
  }
  for (const NamedCounter& c : counters) {
    proto::Counter* out = set->add_counters();
    out->set_name(c.name);
    out->set_value(static_cast<uint64_t>(*c.value));
  }
  return OkStatus();
}

Status UnpackCounters(const proto::TensorSet& set, const std::vector<NamedCounter>& expected) {
  std::unordered_map<std::string_view, const proto::Counter*> by_name;
  for (const proto::Counter& c : set.counters()) {
    if (!by_name.emplace(c.name(), &c).second) {
      return CounterError(c.name(), "present more than once");
    }
  }
  std::unordered_set<std::string_view> expected_names;
  std::vector<int64_t> values;
  values.reserve(expected.size());
  for (const NamedCounter& c : expected) {
    if (c.value == nullptr) return CounterError(c.name, "null");
    if (!expected_names.insert(c.name).second) return CounterError(c.name, "expected twice");
    auto it = by_name.find(c.name);
    if (it == by_name.end()) return CounterError(c.name, "missing");
    SPIRL_RETURN_IF_ERROR(CheckValue(*it->second));
    values.push_back(static_cast<int64_t>(it->second->value()));
  }
  for (const proto::Counter& c : set.counters()) {
    if (!expected_names.contains(c.name())) {
      return CounterError(c.name(), "unexpected (not a counter of this checkpoint)");
    }
  }
  for (size_t i = 0; i < expected.size(); ++i) *expected[i].value = values[i];
  return OkStatus();
}

StatusOr<int64_t> FindCounter(const proto::TensorSet& set, std::string_view name) {
  const proto::Counter* found = nullptr;
  for (const proto::Counter& c : set.counters()) {
    if (c.name() != name) continue;
    if (found != nullptr) return CounterError(name, "present more than once");
    found = &c;
  }
  if (found == nullptr) return CounterError(name, "missing");
  SPIRL_RETURN_IF_ERROR(CheckValue(*found));
  return static_cast<int64_t>(found->value());
}

std::vector<NamedCounter> CountersUnderPrefix(std::vector<NamedCounter> counters,
                                              const std::string& prefix) {
  if (!prefix.empty()) {
    for (NamedCounter& c : counters) c.name = prefix + "/" + c.name;
  }
  return counters;
}

StatusOr<int64_t> DecodeLegacyCounter(float high, float low) {
  for (float half : {high, low}) {
    if (!(half >= 0.0f && half < kLegacyHalfLimit) || std::floor(half) != half) {
      return InvalidArgumentError("legacy counter half " + std::to_string(half) +
                                  " is not an integer in [0, 2^24)");
    }
  }
  return (static_cast<int64_t>(high) << kLegacyLowBits) | static_cast<int64_t>(low);
}

Status UpgradeLegacyCounterColumns(proto::TensorSet* set, std::string_view tensor_name,
                                   const std::vector<std::string>& names) {
  const int index = TensorIndex(*set, tensor_name);
  if (index < 0) return OkStatus();
  const proto::Tensor& t = set->tensors(index);
  const int64_t n = static_cast<int64_t>(names.size());
  if (!HasShape(t, 2, n)) {
    return InvalidArgumentError("legacy counter tensor " + Quoted(tensor_name) + ": expected [2, " +
                                std::to_string(n) + "] with " + std::to_string(2 * n) +
                                " values (one column per counter)");
  }
  std::vector<int64_t> values;
  values.reserve(names.size());
  for (int64_t i = 0; i < n; ++i) {
    if (HasCounter(*set, names[i])) {
      return CounterError(names[i],
                          "stored both by name and in the legacy tensor " + Quoted(tensor_name));
    }
    // Column-major: column i is {data[2i], data[2i + 1]} = {high, low}.
    StatusOr<int64_t> v =
        DecodeLegacyCounter(t.data(static_cast<int>(2 * i)), t.data(static_cast<int>(2 * i + 1)));
    if (!v.ok()) {
      return v.status().WithContext("legacy counter tensor " + Quoted(tensor_name) + ", column " +
                                    std::to_string(i) + " (" + names[i] + ")");
    }
    values.push_back(*v);
  }
  set->mutable_tensors()->DeleteSubrange(index, 1);
  for (size_t i = 0; i < names.size(); ++i) {
    proto::Counter* c = set->add_counters();
    c->set_name(names[i]);
    c->set_value(static_cast<uint64_t>(values[i]));
  }
  return OkStatus();
}

Status UpgradeLegacyCounterTensors(proto::TensorSet* set, const std::vector<std::string>& names) {
  for (const std::string& name : names) {
    const int index = TensorIndex(*set, name);
    if (index < 0) continue;
    const proto::Tensor& t = set->tensors(index);
    if (!HasShape(t, 1, 2)) {
      return InvalidArgumentError("legacy counter tensor " + Quoted(name) +
                                  ": expected [1, 2] (high and low 24 bits)");
    }
    if (HasCounter(*set, name)) {
      return CounterError(name, "stored both by name and as a legacy tensor");
    }
    StatusOr<int64_t> v = DecodeLegacyCounter(t.data(0), t.data(1));
    if (!v.ok()) return v.status().WithContext("legacy counter tensor " + Quoted(name));
    set->mutable_tensors()->DeleteSubrange(index, 1);
    proto::Counter* c = set->add_counters();
    c->set_name(name);
    c->set_value(static_cast<uint64_t>(*v));
  }
  return OkStatus();
}

}  // namespace spirl::io
