#pragma once
// UniformSelector: chooses every present key with probability 1/size, ignoring priorities.
// Keys live in a dense vector with a key -> index map; Delete swaps the last key into the
// freed slot, so Insert, Delete and Sample are all O(1).

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "replay/table/item_selector.h"

namespace spirl::replay {

// Threading: not thread-safe; the owning Table calls it with its mutex held.
class UniformSelector : public ItemSelector {
 public:
  UniformSelector() = default;

  Status Insert(Key key, double priority) override;
  Status Update(Key key, double priority) override;
  Status Delete(Key key) override;
  KeyWithProbability Sample(nn::Rng* rng) override;
  void Clear() override;
  int64_t size() const override { return static_cast<int64_t>(keys_.size()); }
  std::string DebugString() const override { return "UniformSelector"; }

 private:
  std::vector<Key> keys_;                  // dense, order is arbitrary
  std::unordered_map<Key, size_t> index_;  // key -> position in keys_
};

}  // namespace spirl::replay
