#include "actor/service/transition_block.h"

#include "common/status.h"

namespace spirl::actor {
namespace {

template <typename T, typename Field>
void MoveFront(std::vector<T>* from, size_t n, Field* to) {
  to->Reserve(static_cast<int>(n));
  for (size_t i = 0; i < n; ++i) to->Add((*from)[i]);
  from->erase(from->begin(), from->begin() + static_cast<std::ptrdiff_t>(n));
}

}  // namespace

void TransitionBlock::Clear() {
  obs.clear();
  action.clear();
  reward.clear();
  next_obs.clear();
  done.clear();
  discount.clear();
  env_steps.clear();
  policy_version.clear();
  env.clear();
}

void TransitionBlock::Append(std::span<const float> start, std::span<const float> executed,
                             float sum_reward, std::span<const float> next, bool is_done,
                             uint32_t steps, uint64_t version, int env_index,
                             float bootstrap_discount) {
  SPIRL_CHECK(static_cast<int>(start.size()) == obs_dim &&
                  static_cast<int>(next.size()) == obs_dim &&
                  static_cast<int>(executed.size()) == action_dim,
              "TransitionBlock::Append: wrong observation or action size");
  SPIRL_CHECK(reward.empty() || (bootstrap_discount > 0.0f) == !discount.empty(),
              "TransitionBlock::Append: one-step and k-step transitions in one block");
  if (bootstrap_discount > 0.0f) discount.push_back(bootstrap_discount);
  obs.insert(obs.end(), start.begin(), start.end());
  action.insert(action.end(), executed.begin(), executed.end());
  reward.push_back(sum_reward);
  next_obs.insert(next_obs.end(), next.begin(), next.end());
  done.push_back(is_done ? 1.0f : 0.0f);
  env_steps.push_back(steps);
  policy_version.push_back(version);
  env.push_back(env_index);
}

proto::InsertBatch TransitionBlock::TakeBatch(int n) {
  SPIRL_CHECK(n >= 0 && n <= size(), "TransitionBlock::TakeBatch beyond the block");
  proto::InsertBatch batch;
  const size_t count = static_cast<size_t>(n);
  batch.set_count(static_cast<uint32_t>(n));
  MoveFront(&obs, count * obs_dim, batch.mutable_obs());
  MoveFront(&action, count * action_dim, batch.mutable_action());
  MoveFront(&reward, count, batch.mutable_reward());
  MoveFront(&next_obs, count * obs_dim, batch.mutable_next_obs());
  MoveFront(&done, count, batch.mutable_done());
  if (!discount.empty()) MoveFront(&discount, count, batch.mutable_discount());
  MoveFront(&env_steps, count, batch.mutable_env_steps());
  MoveFront(&policy_version, count, batch.mutable_policy_version());
  env.erase(env.begin(), env.begin() + n);
  return batch;
}

}  // namespace spirl::actor
