#include "replay/table/fifo_selector.h"

namespace spirl::replay {

Status FifoSelector::Insert(Key key, double priority) {
  SPIRL_RETURN_IF_ERROR(ValidatePriority(priority));
  if (node_.find(key) != node_.end()) {
    return InvalidArgumentError("FifoSelector: key " + std::to_string(key) + " is already present");
  }
  order_.push_back(key);
  node_.emplace(key, std::prev(order_.end()));
  return OkStatus();
}

Status FifoSelector::Update(Key key, double priority) {
  SPIRL_RETURN_IF_ERROR(ValidatePriority(priority));
  if (node_.find(key) == node_.end()) {
    return NotFoundError("FifoSelector: key " + std::to_string(key) + " not found");
  }
  return OkStatus();  // age, not priority, decides
}

Status FifoSelector::Delete(Key key) {
  auto it = node_.find(key);
  if (it == node_.end()) {
    return NotFoundError("FifoSelector: key " + std::to_string(key) + " not found");
  }
  order_.erase(it->second);
  node_.erase(it);
  return OkStatus();
}

KeyWithProbability FifoSelector::Sample(nn::Rng* /*rng*/) {
  SPIRL_CHECK(!order_.empty(), "FifoSelector::Sample on an empty selector");
  return {order_.front(), 1.0};
}

void FifoSelector::Clear() {
  order_.clear();
  node_.clear();
}

}  // namespace spirl::replay
