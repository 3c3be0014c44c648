#pragma once
// SumTree: a binary tree over a growable array of non-negative leaf values in which every
// inner node holds the sum of its children, so prefix-sum search (the core of proportional
// prioritized sampling) and single-leaf updates are O(log n). Inner nodes are recomputed
// from their children on every update (never adjusted by deltas), so no rounding drift
// accumulates however many updates are made.

#include <cstdint>
#include <vector>

namespace spirl::replay {

// Threading: not thread-safe; its owner (PrioritizedSelector) serialises access.
class SumTree {
 public:
  // Storage for `initial_capacity` leaves (rounded up to a power of two); grows by doubling.
  explicit SumTree(int64_t initial_capacity = 1024);

  int64_t size() const { return size_; }
  // The sum of all leaves (the root).
  double total() const { return nodes_[1]; }

  // Appends a leaf at index size(). value >= 0 and finite required (checked).
  void PushBack(double value);
  // Removes the last leaf.
  void PopBack();
  // Sets leaf `index` (< size()). value >= 0 and finite required (checked).
  void Set(int64_t index, double value);
  double Get(int64_t index) const;
  // Removes every leaf (keeps the storage).
  void Clear();

  // Returns the leaf i with prefix(i) <= u < prefix(i) + value(i), where prefix(i) is the
  // sum of leaves before i, clamping u to the last leaf with a positive value when rounding
  // puts it past the end. Never returns a zero-valued leaf. total() > 0 required (checked).
  int64_t Find(double u) const;

 private:
  void Grow();
  void Recompute(int64_t node);  // from a leaf's node up to the root

  int64_t capacity_;           // leaves; a power of two
  int64_t size_ = 0;           // leaves in use: [0, size_)
  std::vector<double> nodes_;  // 1-based heap layout; leaf i is nodes_[capacity_ + i]
};

}  // namespace spirl::replay
