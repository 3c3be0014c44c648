#include "replay/table/uniform_selector.h"

namespace spirl::replay {

Status UniformSelector::Insert(Key key, double priority) {
  SPIRL_RETURN_IF_ERROR(ValidatePriority(priority));
  auto [it, inserted] = index_.try_emplace(key, keys_.size());
  if (!inserted) {
    return InvalidArgumentError("UniformSelector: key " + std::to_string(key) +
                                " is already present");
  }
  keys_.push_back(key);
  return OkStatus();
}

Status UniformSelector::Update(Key key, double priority) {
  SPIRL_RETURN_IF_ERROR(ValidatePriority(priority));
  if (index_.find(key) == index_.end()) {
    return NotFoundError("UniformSelector: key " + std::to_string(key) + " not found");
  }
  return OkStatus();  // priorities do not matter for uniform sampling
}

Status UniformSelector::Delete(Key key) {
  auto it = index_.find(key);
  if (it == index_.end()) {
    return NotFoundError("UniformSelector: key " + std::to_string(key) + " not found");
  }
  const size_t slot = it->second;
  const Key last = keys_.back();
  keys_[slot] = last;
  index_[last] = slot;
  keys_.pop_back();
  index_.erase(key);  // after the update above, which is a no-op when key == last
  return OkStatus();
}

KeyWithProbability UniformSelector::Sample(nn::Rng* rng) {
  SPIRL_CHECK(!keys_.empty(), "UniformSelector::Sample on an empty selector");
  const uint64_t n = keys_.size();
  return {keys_[UniformIndex(rng, n)], 1.0 / static_cast<double>(n)};
}

void UniformSelector::Clear() {
  keys_.clear();
  index_.clear();
}

}  // namespace spirl::replay
