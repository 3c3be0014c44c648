#pragma once
// Tape: reverse-mode automatic differentiation over Eigen matrices. Ops (common/nn/ops.h)
// record a node with its value and a backward function; Backward() walks the nodes in
// reverse and accumulates gradients into inputs and into Parameter::grad.
// A tape is used by one thread at a time; Clear() it (or make a new one) per step.

#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "common/nn/parameter.h"
#include "common/nn/tensor.h"

namespace spirl::nn {

class Tape;

// Handle to a node on a tape: cheap to copy, valid until the tape is cleared.
class Var {
 public:
  Var() = default;
  const Matrix& value() const;
  // Gradient of the last Backward()'s output w.r.t. this node (empty if it got none).
  const Matrix& grad() const;
  int rows() const { return static_cast<int>(value().rows()); }
  int cols() const { return static_cast<int>(value().cols()); }
  float scalar() const;  // value of a 1 x 1 node
  bool requires_grad() const;
  Tape* tape() const { return tape_; }
  int index() const { return index_; }
  bool valid() const { return tape_ != nullptr; }

 private:
  friend class Tape;
  Var(Tape* tape, int index) : tape_(tape), index_(index) {}
  Tape* tape_ = nullptr;
  int index_ = -1;
};

// The recorder. Nodes are stored in creation order, which is a topological order.
class Tape {
 public:
  // Called once per node in reverse order; reads the node's gradient via out.grad() and
  // accumulates into its inputs with AccumulateGrad.
  using BackwardFn = std::function<void(Tape& tape, const Var& out)>;

  Tape();
  Tape(const Tape&) = delete;
  Tape& operator=(const Tape&) = delete;

  // A leaf that receives no gradient.
  Var Constant(Matrix value);
  // A leaf that receives a gradient (read it with Var::grad() after Backward).
  Var Input(Matrix value);
  // A leaf bound to a parameter: Backward adds its gradient into param->grad (unless the
  // parameter is frozen, i.e. trainable == false, or `track_grad` is false). The node refers
  // to param->value without copying it: do not change the value before Backward().
  Var Param(Parameter* param, bool track_grad = true);

  // Records an op node. `inputs` decide whether the node needs a gradient.
  Var Record(Matrix value, std::initializer_list<Var> inputs, BackwardFn backward);
  Var Record(Matrix value, const std::vector<Var>& inputs, BackwardFn backward);

  // Backpropagates from a 1 x 1 node (seed 1) or from any node with an explicit seed.
  void Backward(const Var& output);
  void Backward(const Var& output, const Matrix& seed);

  // Adds `g` to the gradient of `v` (no-op when v needs none). g must have v's shape.
  template <typename Expr>
  void AccumulateGrad(const Var& v, const Expr& g);
  // Same, taking ownership of a gradient computed into its own matrix (saves a copy).
  void AccumulateGrad(const Var& v, Matrix&& g);
  // Adds `g` to the block of v's gradient at (row, col) with g's shape (the rest of the
  // gradient gets nothing); AccumulateGradRows is the block of whole rows.
  template <typename Expr>
  void AccumulateGradBlock(const Var& v, Eigen::Index row, Eigen::Index col, const Expr& g);
  template <typename Expr>
  void AccumulateGradRows(const Var& v, Eigen::Index row, const Expr& g) {
    AccumulateGradBlock(v, row, 0, g);
  }

  // Drops every node (Vars become invalid) but keeps the node storage for reuse.
  void Clear();
  int size() const { return static_cast<int>(size_); }

  // Read access for Var.
  const Matrix& ValueOf(int index) const {
    const Node& n = *nodes_[index];
    return n.param_value != nullptr ? *n.param_value : n.value;
  }
  const Matrix& GradOf(int index) const;
  bool RequiresGrad(int index) const { return nodes_[index]->requires_grad; }

 private:
  struct Node {
    Matrix value;
    Matrix grad;                          // own accumulator (used unless param_grad is set)
    Matrix* param_grad = nullptr;         // Parameter::grad for parameter leaves
    const Matrix* param_value = nullptr;  // Parameter::value for parameter leaves
    bool requires_grad = false;
    bool has_grad = false;
    BackwardFn backward;
  };
  Node& NewNode();
  Var RecordNode(Matrix value, std::span<const Var> inputs, BackwardFn backward);
  std::vector<std::unique_ptr<Node>> nodes_;
  size_t size_ = 0;
};

template <typename Expr>
void Tape::AccumulateGrad(const Var& v, const Expr& g) {
  Node& node = *nodes_[v.index_];
  if (!node.requires_grad) return;
  if (node.param_grad != nullptr) {
    node.param_grad->noalias() += g;
    node.has_grad = true;
    return;
  }
  if (!node.has_grad) {
    node.grad.noalias() = g;
    node.has_grad = true;
  } else {
    node.grad.noalias() += g;
  }
}

template <typename Expr>
void Tape::AccumulateGradBlock(const Var& v, Eigen::Index row, Eigen::Index col, const Expr& g) {
  Node& node = *nodes_[v.index_];
  if (!node.requires_grad) return;
  Matrix* target = node.param_grad != nullptr ? node.param_grad : &node.grad;
  if (node.param_grad == nullptr && !node.has_grad) {
    const Matrix& value = ValueOf(v.index_);
    target->setZero(value.rows(), value.cols());
  }
  node.has_grad = true;
  target->block(row, col, g.rows(), g.cols()).noalias() += g;
}

}  // namespace spirl::nn
