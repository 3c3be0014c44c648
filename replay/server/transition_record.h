#pragma once
// Transition records: the compact binary payload one replay table item holds, one high-level
// transition (policy_version, env_steps, reward, done, obs, action, next_obs, and the
// bootstrap discount of a k-step transition). Layout, all little-endian: [u32 obs_dim]
// [u32 action_dim][u64 policy_version][u32 env_steps][f32 reward][f32 done][f32 obs[obs_dim]]
// [f32 action[action_dim]][f32 next_obs[obs_dim]], then [f32 discount] only for a transition
// inserted with one (InsertBatch.discount): a one-step record is the format's first version
// byte for byte, so older checkpoints and insert logs load unchanged.
// Encoding reads straight from an InsertBatch and decoding writes straight into a
// SampleBatch, so no per-field allocation happens on either path.
// Threading: free functions on caller-owned data; safe from any thread.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"
#include "proto/service.pb.h"

namespace spirl::replay {

inline constexpr size_t kTransitionHeaderBytes = 28;

// One transition as plain data (tests, tools).
struct Transition {
  uint64_t policy_version = 0;
  uint32_t env_steps = 0;
  float reward = 0.0f;
  float done = 0.0f;
  std::vector<float> obs;
  std::vector<float> action;
  std::vector<float> next_obs;  // same length as obs
  float discount = 0.0f;        // gamma^k of a k-step transition; 0 = none (one-step)
};

// Bytes of a one-step record with these dimensions (a record with a discount has 4 more).
inline size_t TransitionRecordBytes(uint32_t obs_dim, uint32_t action_dim) {
  return kTransitionHeaderBytes + 4u * (2u * static_cast<size_t>(obs_dim) + action_dim);
}

// Whether `d` can be a k-step transition's bootstrap discount gamma^k: in (0, 1] (NaN is not).
// The one rule for InsertBatch.discount, stored records and SampleBatch.discount.
inline bool IsBootstrapDiscount(float d) { return d > 0.0f && d <= 1.0f; }

// Whether `bytes` is the length of a record of these dimensions, with or without a discount.
inline bool IsTransitionRecordSize(size_t bytes, uint32_t obs_dim, uint32_t action_dim) {
  const size_t one_step = TransitionRecordBytes(obs_dim, action_dim);
  return bytes == one_step || bytes == one_step + 4;
}

// Encodes `t` (obs and next_obs must have equal length; checked).
std::string EncodeTransition(const Transition& t);

// Encodes transition `index` of `batch`, whose arrays must already have been checked against
// `spec` (ValidateInsertBatch); replaces *out's contents.
void EncodeTransitionFromBatch(const proto::InsertBatch& batch, int index,
                               const proto::EnvSpec& spec, std::string* out);

// Decodes a record. Errors: DataLoss when the bytes are too short or their length disagrees
// with the dimensions in the header.
StatusOr<Transition> DecodeTransition(std::string_view record);

// Writes the record into row `row` of `batch`, whose obs/action/reward/next_obs/done arrays
// must already be sized for at least row + 1 transitions of `spec`; appends its policy
// version and sets *discount to the record's discount (0 when it has none). Errors: DataLoss
// as DecodeTransition, and when the record's dimensions are not `spec`'s.
Status DecodeTransitionInto(std::string_view record, const proto::EnvSpec& spec, int row,
                            proto::SampleBatch* batch, float* discount);

}  // namespace spirl::replay
