#include "replay/server/transition_record.h"

#include <bit>
#include <cstring>

namespace spirl::replay {
namespace {

// memcpy for float arrays that may be empty (memcpy's pointers must be valid even for 0 bytes,
// and an empty vector's data() may be null).
void CopyFloatBytes(void* to, const void* from, size_t bytes) {
  if (bytes > 0) std::memcpy(to, from, bytes);
}

static_assert(std::endian::native == std::endian::little,
              "transition records copy floats as little-endian bytes");

struct Header {
  uint32_t obs_dim = 0;
  uint32_t action_dim = 0;
  uint64_t policy_version = 0;
  uint32_t env_steps = 0;
  float reward = 0.0f;
  float done = 0.0f;
  float discount = 0.0f;  // not in the header: the record's trailing float, if it has one
};

void WriteHeader(const Header& h, char* p) {
  std::memcpy(p + 0, &h.obs_dim, 4);
  std::memcpy(p + 4, &h.action_dim, 4);
  std::memcpy(p + 8, &h.policy_version, 8);
  std::memcpy(p + 16, &h.env_steps, 4);
  std::memcpy(p + 20, &h.reward, 4);
  std::memcpy(p + 24, &h.done, 4);
}

StatusOr<Header> ReadHeader(std::string_view record) {
  if (record.size() < kTransitionHeaderBytes) {
    return DataLossError("transition record of " + std::to_string(record.size()) +
                         " bytes is shorter than its " + std::to_string(kTransitionHeaderBytes) +
                         "-byte header");
  }
  Header h;
  const char* p = record.data();
  std::memcpy(&h.obs_dim, p + 0, 4);
  std::memcpy(&h.action_dim, p + 4, 4);
  std::memcpy(&h.policy_version, p + 8, 8);
  std::memcpy(&h.env_steps, p + 16, 4);
  std::memcpy(&h.reward, p + 20, 4);
  std::memcpy(&h.done, p + 24, 4);
  if (h.obs_dim > (1u << 24) || h.action_dim > (1u << 24) ||
      !IsTransitionRecordSize(record.size(), h.obs_dim, h.action_dim)) {
    return DataLossError("transition record of " + std::to_string(record.size()) +
                         " bytes does not match obs_dim " + std::to_string(h.obs_dim) +
                         ", action_dim " + std::to_string(h.action_dim));
  }
  const size_t one_step = TransitionRecordBytes(h.obs_dim, h.action_dim);
  if (record.size() > one_step) {
    std::memcpy(&h.discount, record.data() + one_step, 4);
    if (!IsBootstrapDiscount(h.discount)) {
      return DataLossError("transition record's discount " + std::to_string(h.discount) +
                           " is not in (0, 1]");
    }
  }
  return h;
}

}  // namespace

std::string EncodeTransition(const Transition& t) {
  SPIRL_CHECK(t.obs.size() == t.next_obs.size(), "obs and next_obs differ in length");
  SPIRL_CHECK(t.discount == 0.0f || IsBootstrapDiscount(t.discount),
              "a transition's discount must be 0 (none) or in (0, 1]");
  const auto obs_dim = static_cast<uint32_t>(t.obs.size());
  const auto action_dim = static_cast<uint32_t>(t.action.size());
  const size_t one_step = TransitionRecordBytes(obs_dim, action_dim);
  std::string out(one_step + (t.discount != 0.0f ? 4 : 0), '\0');
  WriteHeader({obs_dim, action_dim, t.policy_version, t.env_steps, t.reward, t.done}, out.data());
  char* p = out.data() + kTransitionHeaderBytes;
  CopyFloatBytes(p, t.obs.data(), 4 * t.obs.size());
  p += 4 * t.obs.size();
  CopyFloatBytes(p, t.action.data(), 4 * t.action.size());
  p += 4 * t.action.size();
  CopyFloatBytes(p, t.next_obs.data(), 4 * t.next_obs.size());
  if (t.discount != 0.0f) std::memcpy(out.data() + one_step, &t.discount, 4);
  return out;
}

void EncodeTransitionFromBatch(const proto::InsertBatch& batch, int index,
                               const proto::EnvSpec& spec, std::string* out) {
  const uint32_t obs_dim = spec.obs_dim();
  const uint32_t action_dim = spec.action_dim();
  const size_t one_step = TransitionRecordBytes(obs_dim, action_dim);
  const bool has_discount = batch.discount_size() > 0;
  out->resize(one_step + (has_discount ? 4 : 0));
  const auto i = static_cast<size_t>(index);
  WriteHeader({obs_dim, action_dim, batch.policy_version(index), batch.env_steps(index),
               batch.reward(index), batch.done(index)},
              out->data());
  char* p = out->data() + kTransitionHeaderBytes;
  CopyFloatBytes(p, batch.obs().data() + i * obs_dim, 4u * obs_dim);
  p += 4u * obs_dim;
  CopyFloatBytes(p, batch.action().data() + i * action_dim, 4u * action_dim);
  p += 4u * action_dim;
  CopyFloatBytes(p, batch.next_obs().data() + i * obs_dim, 4u * obs_dim);
  if (has_discount) {
    const float discount = batch.discount(index);
    std::memcpy(out->data() + one_step, &discount, 4);
  }
}

StatusOr<Transition> DecodeTransition(std::string_view record) {
  SPIRL_ASSIGN_OR_RETURN(Header h, ReadHeader(record));
  Transition t;
  t.policy_version = h.policy_version;
  t.env_steps = h.env_steps;
  t.reward = h.reward;
  t.done = h.done;
  t.obs.resize(h.obs_dim);
  t.action.resize(h.action_dim);
  t.next_obs.resize(h.obs_dim);
  const char* p = record.data() + kTransitionHeaderBytes;
  CopyFloatBytes(t.obs.data(), p, 4u * h.obs_dim);
  p += 4u * h.obs_dim;
  CopyFloatBytes(t.action.data(), p, 4u * h.action_dim);
  p += 4u * h.action_dim;
  CopyFloatBytes(t.next_obs.data(), p, 4u * h.obs_dim);
  t.discount = h.discount;
  return t;
}

Status DecodeTransitionInto(std::string_view record, const proto::EnvSpec& spec, int row,
                            proto::SampleBatch* batch, float* discount) {
  SPIRL_ASSIGN_OR_RETURN(Header h, ReadHeader(record));
  if (h.obs_dim != spec.obs_dim() || h.action_dim != spec.action_dim()) {
    return DataLossError("transition record has obs_dim " + std::to_string(h.obs_dim) +
                         ", action_dim " + std::to_string(h.action_dim) +
                         "; the replay's spec is " + std::to_string(spec.obs_dim()) + ", " +
                         std::to_string(spec.action_dim()));
  }
  const auto r = static_cast<size_t>(row);
  const char* p = record.data() + kTransitionHeaderBytes;
  CopyFloatBytes(batch->mutable_obs()->mutable_data() + r * h.obs_dim, p, 4u * h.obs_dim);
  p += 4u * h.obs_dim;
  CopyFloatBytes(batch->mutable_action()->mutable_data() + r * h.action_dim, p, 4u * h.action_dim);
  p += 4u * h.action_dim;
  CopyFloatBytes(batch->mutable_next_obs()->mutable_data() + r * h.obs_dim, p, 4u * h.obs_dim);
  batch->mutable_reward()->Set(row, h.reward);
  batch->mutable_done()->Set(row, h.done);
  batch->add_policy_version(h.policy_version);
  *discount = h.discount;
  return OkStatus();
}

}  // namespace spirl::replay
