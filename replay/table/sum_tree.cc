#include "replay/table/sum_tree.h"

#include <cmath>
#include <utility>

#include "common/status.h"

namespace spirl::replay {

SumTree::SumTree(int64_t initial_capacity) {
  SPIRL_CHECK(initial_capacity > 0, "SumTree needs a positive capacity");
  capacity_ = 1;
  while (capacity_ < initial_capacity) capacity_ *= 2;
  nodes_.assign(2 * capacity_, 0.0);
}

void SumTree::PushBack(double value) {
  if (size_ == capacity_) Grow();
  ++size_;
  Set(size_ - 1, value);
}

void SumTree::PopBack() {
  SPIRL_CHECK(size_ > 0, "SumTree::PopBack on an empty tree");
  Set(size_ - 1, 0.0);
  --size_;
}

void SumTree::Set(int64_t index, double value) {
  SPIRL_CHECK(index >= 0 && index < size_, "SumTree::Set index out of range");
  SPIRL_CHECK(std::isfinite(value) && value >= 0.0, "SumTree values must be finite and >= 0");
  const int64_t node = capacity_ + index;
  nodes_[node] = value;
  Recompute(node);
}

double SumTree::Get(int64_t index) const {
  SPIRL_CHECK(index >= 0 && index < size_, "SumTree::Get index out of range");
  return nodes_[capacity_ + index];
}

void SumTree::Clear() {
  nodes_.assign(nodes_.size(), 0.0);
  size_ = 0;
}

int64_t SumTree::Find(double u) const {
  SPIRL_CHECK(total() > 0.0, "SumTree::Find needs a positive total");
  if (u < 0.0) u = 0.0;
  int64_t node = 1;
  while (node < capacity_) {
    const int64_t left = 2 * node;
    // Go right only when u is past the left subtree and the right one has mass; this keeps
    // the walk on positive-valued subtrees even when rounding makes u overshoot.
    if (u < nodes_[left] || nodes_[left + 1] <= 0.0) {
      node = left;
    } else {
      u -= nodes_[left];
      node = left + 1;
    }
  }
  return node - capacity_;
}

void SumTree::Grow() {
  std::vector<double> grown(4 * capacity_, 0.0);
  const int64_t new_capacity = 2 * capacity_;
  for (int64_t i = 0; i < size_; ++i) grown[new_capacity + i] = nodes_[capacity_ + i];
  for (int64_t node = new_capacity - 1; node >= 1; --node) {
    grown[node] = grown[2 * node] + grown[2 * node + 1];
  }
  nodes_ = std::move(grown);
  capacity_ = new_capacity;
}

void SumTree::Recompute(int64_t node) {
  for (node /= 2; node >= 1; node /= 2) nodes_[node] = nodes_[2 * node] + nodes_[2 * node + 1];
}

}  // namespace spirl::replay
