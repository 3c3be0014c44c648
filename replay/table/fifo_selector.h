#pragma once
// FifoSelector: the remover that always chooses the oldest present key (the one inserted
// first), ignoring priorities. Keys are kept in insertion order in a linked list with a
// key -> node map, so Insert, Delete of any key and Sample are O(1).

#include <cstdint>
#include <list>
#include <string>
#include <unordered_map>

#include "replay/table/item_selector.h"

namespace spirl::replay {

// Threading: not thread-safe; the owning Table calls it with its mutex held.
class FifoSelector : public ItemSelector {
 public:
  FifoSelector() = default;

  Status Insert(Key key, double priority) override;
  Status Update(Key key, double priority) override;
  Status Delete(Key key) override;
  // The oldest key, with probability 1 (the choice is deterministic). The Rng is unused.
  KeyWithProbability Sample(nn::Rng* rng) override;
  void Clear() override;
  int64_t size() const override { return static_cast<int64_t>(order_.size()); }
  std::string DebugString() const override { return "FifoSelector"; }

 private:
  std::list<Key> order_;                                    // oldest first
  std::unordered_map<Key, std::list<Key>::iterator> node_;  // key -> its place in order_
};

}  // namespace spirl::replay
