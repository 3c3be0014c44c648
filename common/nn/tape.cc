#include "common/nn/tape.h"

#include "common/malloc_tuning.h"
#include "common/nn/gemm_blocking.h"
#include "common/status.h"

namespace spirl::nn {

const Matrix& Var::value() const { return tape_->ValueOf(index_); }
const Matrix& Var::grad() const { return tape_->GradOf(index_); }
bool Var::requires_grad() const { return tape_->RequiresGrad(index_); }
float Var::scalar() const {
  SPIRL_CHECK(rows() == 1 && cols() == 1, "scalar() on a non-scalar node");
  return value()(0, 0);
}

const Matrix& Tape::GradOf(int index) const {
  static const Matrix kNoGradient;
  const Node& n = *nodes_[index];
  if (!n.has_grad) return kNoGradient;
  return n.param_grad != nullptr ? *n.param_grad : n.grad;
}

Tape::Tape() {
  // Every numerical workload records on a tape, so this is where the allocator tuning and
  // the fixed product blocking that Eigen's GEMM needs are guaranteed to have happened.
  TuneMallocForNumerics();
  FixGemmBlocking();
}

Tape::Node& Tape::NewNode() {
  if (size_ == nodes_.size()) nodes_.push_back(std::make_unique<Node>());
  Node& node = *nodes_[size_++];
  node.param_grad = nullptr;
  node.param_value = nullptr;
  node.requires_grad = false;
  node.has_grad = false;
  node.backward = nullptr;
  return node;
}

Var Tape::Constant(Matrix value) {
  Node& node = NewNode();
  node.value = std::move(value);
  return Var(this, static_cast<int>(size_ - 1));
}

Var Tape::Input(Matrix value) {
  Node& node = NewNode();
  node.value = std::move(value);
  node.requires_grad = true;
  return Var(this, static_cast<int>(size_ - 1));
}

Var Tape::Param(Parameter* param, bool track_grad) {
  Node& node = NewNode();
  node.param_value = &param->value;
  node.requires_grad = track_grad && param->trainable;
  if (node.requires_grad) {
    if (param->grad.rows() != param->value.rows() || param->grad.cols() != param->value.cols()) {
      param->ZeroGrad();
    }
    node.param_grad = &param->grad;
  }
  return Var(this, static_cast<int>(size_ - 1));
}

Var Tape::Record(Matrix value, std::initializer_list<Var> inputs, BackwardFn backward) {
  return RecordNode(std::move(value), std::span<const Var>(inputs.begin(), inputs.size()),
                    std::move(backward));
}

Var Tape::Record(Matrix value, const std::vector<Var>& inputs, BackwardFn backward) {
  return RecordNode(std::move(value), std::span<const Var>(inputs), std::move(backward));
}

Var Tape::RecordNode(Matrix value, std::span<const Var> inputs, BackwardFn backward) {
  bool requires_grad = false;
  for (const Var& v : inputs) {
    SPIRL_CHECK(v.tape_ == this, "op input recorded on another tape (or invalid Var)");
    requires_grad = requires_grad || nodes_[v.index_]->requires_grad;
  }
  Node& node = NewNode();
  node.value = std::move(value);
  node.requires_grad = requires_grad;
  if (requires_grad) node.backward = std::move(backward);
  return Var(this, static_cast<int>(size_ - 1));
}

void Tape::Backward(const Var& output) {
  SPIRL_CHECK(output.rows() == 1 && output.cols() == 1,
              "Backward(output) needs a 1 x 1 output; pass a seed for other shapes");
  Backward(output, Matrix::Ones(1, 1));
}

void Tape::Backward(const Var& output, const Matrix& seed) {
  SPIRL_CHECK(output.tape_ == this, "Backward on a Var from another tape");
  SPIRL_CHECK(seed.rows() == output.rows() && seed.cols() == output.cols(), "seed shape mismatch");
  for (size_t i = 0; i < size_; ++i) nodes_[i]->has_grad = false;
  AccumulateGrad(output, seed);
  for (int i = output.index_; i >= 0; --i) {
    Node& node = *nodes_[i];
    if (!node.has_grad || !node.backward) continue;
    node.backward(*this, Var(this, i));
  }
}

void Tape::AccumulateGrad(const Var& v, Matrix&& g) {
  Node& node = *nodes_[v.index_];
  if (!node.requires_grad) return;
  if (node.param_grad == nullptr && !node.has_grad) {
    node.grad = std::move(g);
    node.has_grad = true;
    return;
  }
  AccumulateGrad<Matrix>(v, g);
}

void Tape::Clear() {
  for (size_t i = 0; i < size_; ++i) {
    nodes_[i]->backward = nullptr;
    nodes_[i]->param_grad = nullptr;
    nodes_[i]->param_value = nullptr;
  }
  size_ = 0;
}

}  // namespace spirl::nn
