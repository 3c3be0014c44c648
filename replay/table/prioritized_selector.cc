#include "replay/table/prioritized_selector.h"

#include <cmath>

namespace spirl::replay {

PrioritizedSelector::PrioritizedSelector(double priority_exponent) : alpha_(priority_exponent) {
  SPIRL_CHECK(std::isfinite(alpha_) && alpha_ >= 0.0,
              "PrioritizedSelector: priority exponent must be finite and >= 0");
}

double PrioritizedSelector::Weight(double priority) const {
  // pow(0, 0) is 1, so alpha = 0 gives zero-priority items the same weight as the others.
  return std::pow(priority, alpha_);
}

Status PrioritizedSelector::Insert(Key key, double priority) {
  SPIRL_RETURN_IF_ERROR(ValidatePriority(priority));
  const double weight = Weight(priority);
  if (!std::isfinite(weight)) {
    return InvalidArgumentError("PrioritizedSelector: priority^alpha overflows for priority " +
                                std::to_string(priority));
  }
  auto [it, inserted] = slot_.try_emplace(key, static_cast<int64_t>(keys_.size()));
  if (!inserted) {
    return InvalidArgumentError("PrioritizedSelector: key " + std::to_string(key) +
                                " is already present");
  }
  keys_.push_back(key);
  tree_.PushBack(weight);
  return OkStatus();
}

Status PrioritizedSelector::Update(Key key, double priority) {
  SPIRL_RETURN_IF_ERROR(ValidatePriority(priority));
  const double weight = Weight(priority);
  if (!std::isfinite(weight)) {
    return InvalidArgumentError("PrioritizedSelector: priority^alpha overflows for priority " +
                                std::to_string(priority));
  }
  auto it = slot_.find(key);
  if (it == slot_.end()) {
    return NotFoundError("PrioritizedSelector: key " + std::to_string(key) + " not found");
  }
  tree_.Set(it->second, weight);
  return OkStatus();
}

Status PrioritizedSelector::Delete(Key key) {
  auto it = slot_.find(key);
  if (it == slot_.end()) {
    return NotFoundError("PrioritizedSelector: key " + std::to_string(key) + " not found");
  }
  const int64_t slot = it->second;
  const int64_t last = static_cast<int64_t>(keys_.size()) - 1;
  if (slot != last) {
    const Key moved = keys_[last];
    keys_[slot] = moved;
    slot_[moved] = slot;
    tree_.Set(slot, tree_.Get(last));
  }
  keys_.pop_back();
  tree_.PopBack();
  slot_.erase(key);
  return OkStatus();
}

KeyWithProbability PrioritizedSelector::Sample(nn::Rng* rng) {
  SPIRL_CHECK(!keys_.empty(), "PrioritizedSelector::Sample on an empty selector");
  const double total = tree_.total();
  if (total <= 0.0) {  // every priority is zero: fall back to uniform
    const uint64_t n = keys_.size();
    return {keys_[UniformIndex(rng, n)], 1.0 / static_cast<double>(n)};
  }
  const int64_t slot = tree_.Find(rng->Uniform01() * total);
  return {keys_[slot], tree_.Get(slot) / total};
}

StatusOr<double> PrioritizedSelector::Probability(Key key) const {
  auto it = slot_.find(key);
  if (it == slot_.end()) {
    return NotFoundError("PrioritizedSelector: key " + std::to_string(key) + " not found");
  }
  const double total = tree_.total();
  if (total <= 0.0) return 1.0 / static_cast<double>(keys_.size());
  return tree_.Get(it->second) / total;
}

void PrioritizedSelector::Clear() {
  tree_.Clear();
  keys_.clear();
  slot_.clear();
}

std::string PrioritizedSelector::DebugString() const {
  return "PrioritizedSelector(priority_exponent=" + std::to_string(alpha_) + ")";
}

}  // namespace spirl::replay
