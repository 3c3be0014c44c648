#pragma once
// PrioritizedSelector: proportional prioritized sampling (Schaul et al. 2016, as Reverb's
// Prioritized): key i is chosen with probability p_i^alpha / sum_j p_j^alpha. alpha = 0 is
// uniform, alpha = 1 fully proportional. Backed by a SumTree over dense slots with a
// key -> slot map; Delete swaps the last slot into the freed one. Insert, Update, Delete and
// Sample are O(log n). When every priority is zero, keys are chosen uniformly.

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "replay/table/item_selector.h"
#include "replay/table/sum_tree.h"

namespace spirl::replay {

// Threading: not thread-safe; the owning Table calls it with its mutex held.
class PrioritizedSelector : public ItemSelector {
 public:
  // alpha must be finite and >= 0 (checked; validate configs before constructing).
  explicit PrioritizedSelector(double priority_exponent);

  Status Insert(Key key, double priority) override;
  Status Update(Key key, double priority) override;
  Status Delete(Key key) override;
  KeyWithProbability Sample(nn::Rng* rng) override;
  void Clear() override;
  int64_t size() const override { return static_cast<int64_t>(keys_.size()); }
  std::string DebugString() const override;

  // The probability Sample would give `key` now: p^alpha / sum. Errors: NotFound.
  StatusOr<double> Probability(Key key) const;
  double priority_exponent() const { return alpha_; }

 private:
  double Weight(double priority) const;  // p^alpha

  double alpha_;
  SumTree tree_;                           // leaf s holds the weight of keys_[s]
  std::vector<Key> keys_;                  // slot -> key
  std::unordered_map<Key, int64_t> slot_;  // key -> slot
};

}  // namespace spirl::replay
