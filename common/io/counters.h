#pragma once
// Integer counters of checkpoints (step, update, episode and version counts): stored exactly,
// each under its own name, in TensorSet.counters next to the named tensors of common/io's
// tensor format; and the reader of the float encoding that checkpoints used before.
//
// Legacy encoding (checkpoints written before TensorSet.counters): a counter was two floats,
// its high and low 24 bits (value = high * 2^24 + low), either one column of a 2 x n tensor
// holding n counters by position (e.g. "trainer/counters") or a 1 x 2 tensor holding one (an
// optimiser's "<param>/step"). A loader upgrades such a set in memory (UpgradeLegacyCounter*)
// and then reads every counter by name like a new one.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"
#include "proto/tensor.pb.h"

namespace spirl::io {

// One counter by name; `value` is read by PackCounters and overwritten by UnpackCounters.
struct NamedCounter {
  std::string name;
  int64_t* value = nullptr;
};

// Appends one Counter per entry to set->counters, in order. InvalidArgument (naming the
// counter) for an empty name, a name already in the set, a null or a negative value.
Status PackCounters(const std::vector<NamedCounter>& counters, proto::TensorSet* set);

// Copies the counters of `set` into the expected values, all or nothing: nothing is written
// unless every check passes. InvalidArgument (naming the counter) when an expected name is
// missing or present more than once, a counter not in `expected` is present, or a value is
// above INT64_MAX.
Status UnpackCounters(const proto::TensorSet& set, const std::vector<NamedCounter>& expected);

// One counter of `set` by name, with UnpackCounters' checks for it (missing, present twice,
// above INT64_MAX).
StatusOr<int64_t> FindCounter(const proto::TensorSet& set, std::string_view name);

// The counters under a name prefix ("<prefix>/<name>"; the names unchanged for "").
std::vector<NamedCounter> CountersUnderPrefix(std::vector<NamedCounter> counters,
                                              const std::string& prefix);

// Decodes one legacy {high, low} pair; InvalidArgument unless both are integers in
// [0, 2^24).
StatusOr<int64_t> DecodeLegacyCounter(float high, float low);

// Moves the legacy 2 x names.size() tensor `tensor_name` of `set` into set->counters (column
// i as names[i]) and removes it. OK and no change when the set has no such tensor;
// InvalidArgument naming the tensor for another shape or a column that is not an encoding,
// and naming the counter when it is also stored by name.
Status UpgradeLegacyCounterColumns(proto::TensorSet* set, std::string_view tensor_name,
                                   const std::vector<std::string>& names);

// Moves each legacy 1 x 2 tensor named like one of `names` (an optimiser's "<param>/step")
// into set->counters under that name and removes it; names without such a tensor are left
// alone. InvalidArgument naming the tensor for another shape or a pair that is not an
// encoding, and naming the counter when it is also stored by name.
Status UpgradeLegacyCounterTensors(proto::TensorSet* set, const std::vector<std::string>& names);

}  // namespace spirl::io
