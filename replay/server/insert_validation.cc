#include "replay/server/insert_validation.h"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "replay/server/transition_record.h"

namespace spirl::replay {
namespace {

InsertCheck Bad(std::string reason, std::string message) {
  return {false, std::move(reason), std::move(message)};
}

template <typename Field>
bool Sized(const Field& field, uint64_t expected) {
  return static_cast<uint64_t>(field.size()) == expected;
}

std::string ShapeMessage(const char* name, int got, uint32_t count, const char* dim_name,
                         uint64_t dim) {
  return std::string(name) + " has " + std::to_string(got) + " values, expected count " +
         std::to_string(count) + " * " + dim_name + " " + std::to_string(dim) + " = " +
         std::to_string(count * dim);
}

// Index of the first non-finite value, or -1. One branch-free, vectorisable pass over the
// bits (NaN and +-inf are the floats whose exponent bits are all set) finds whether any is
// bad; only then a second pass locates it.
int64_t FirstNonFinite(const float* v, int64_t n) {
  uint32_t bad = 0;
  for (int64_t i = 0; i < n; ++i) {
    uint32_t bits;
    std::memcpy(&bits, v + i, 4);
    bad |= static_cast<uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
  }
  if (bad == 0) return -1;
  for (int64_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return i;
  }
  return -1;
}

}  // namespace

InsertCheck ValidateInsertBatch(const proto::InsertBatch& b, const proto::EnvSpec& spec) {
  const uint32_t n = b.count();
  if (n == 0) return Bad("bad_shape", "count is 0");
  if (!Sized(b.obs(), uint64_t{n} * spec.obs_dim())) {
    return Bad("bad_shape", ShapeMessage("obs", b.obs_size(), n, "obs_dim", spec.obs_dim()));
  }
  if (!Sized(b.next_obs(), uint64_t{n} * spec.obs_dim())) {
    return Bad("bad_shape",
               ShapeMessage("next_obs", b.next_obs_size(), n, "obs_dim", spec.obs_dim()));
  }
  if (!Sized(b.action(), uint64_t{n} * spec.action_dim())) {
    return Bad("bad_shape",
               ShapeMessage("action", b.action_size(), n, "action_dim", spec.action_dim()));
  }
  if (!Sized(b.reward(), n))
    return Bad("bad_shape", ShapeMessage("reward", b.reward_size(), n, "1", 1));
  if (!Sized(b.done(), n)) return Bad("bad_shape", ShapeMessage("done", b.done_size(), n, "1", 1));
  if (!Sized(b.env_steps(), n))
    return Bad("bad_shape", ShapeMessage("env_steps", b.env_steps_size(), n, "1", 1));
  if (!Sized(b.policy_version(), n)) {
    return Bad("bad_shape", ShapeMessage("policy_version", b.policy_version_size(), n, "1", 1));
  }
  if (b.discount_size() != 0 && !Sized(b.discount(), n)) {
    return Bad("bad_shape", "discount has " + std::to_string(b.discount_size()) +
                                " values, expected none (one-step transitions) or count " +
                                std::to_string(n));
  }
  struct Named {
    const char* name;
    const google::protobuf::RepeatedField<float>* field;
  };
  for (const Named& f : {Named{"obs", &b.obs()}, Named{"action", &b.action()},
                         Named{"reward", &b.reward()}, Named{"next_obs", &b.next_obs()},
                         Named{"done", &b.done()}, Named{"discount", &b.discount()}}) {
    const int64_t at = FirstNonFinite(f.field->data(), f.field->size());
    if (at >= 0) {
      return Bad("not_finite", std::string(f.name) + "[" + std::to_string(at) + "] is " +
                                   std::to_string(f.field->Get(static_cast<int>(at))));
    }
  }
  for (int i = 0; i < b.discount_size(); ++i) {
    const float d = b.discount(i);
    if (!IsBootstrapDiscount(d)) {
      return Bad("bad_value",
                 "discount[" + std::to_string(i) + "] is " + std::to_string(d) + ", not in (0, 1]");
    }
  }
  return {};
}

}  // namespace spirl::replay
