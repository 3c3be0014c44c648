#pragma once
// TransitionBlock: high-level transitions collected by an actor, in the InsertBatch layout
// (transition-major float arrays, docs/protocol.md), until they are cut into insert batches.
// Threading: not thread-safe (one actor loop owns it).

#include <cstdint>
#include <span>
#include <vector>

#include "proto/service.pb.h"

namespace spirl::actor {

struct TransitionBlock {
  int obs_dim = 0;
  int action_dim = 0;
  std::vector<float> obs, action, reward, next_obs, done;
  std::vector<float> discount;  // empty (one-step transitions) or one per transition
  std::vector<uint32_t> env_steps;
  std::vector<uint64_t> policy_version;
  std::vector<int> env;  // which environment of the batch produced it (not sent)

  TransitionBlock() = default;
  TransitionBlock(int obs_dim_, int action_dim_) : obs_dim(obs_dim_), action_dim(action_dim_) {}

  int size() const { return static_cast<int>(reward.size()); }
  void Clear();
  // `bootstrap_discount` > 0 (a k-step transition's gamma^k) or 0 (one-step); a block holds
  // one kind only (checked).
  void Append(std::span<const float> start, std::span<const float> executed, float sum_reward,
              std::span<const float> next, bool is_done, uint32_t steps, uint64_t version,
              int env_index, float bootstrap_discount = 0.0f);
  // The first n (<= size()) transitions as an InsertBatch (client_id and sequence unset);
  // they are removed from the block.
  proto::InsertBatch TakeBatch(int n);
};

}  // namespace spirl::actor
