#pragma once
// Parameter: a named trainable tensor with its gradient accumulator. Owned by modules;
// optimisers, checkpoints and snapshots see them through ParameterList.

#include <string>
#include <vector>

#include "common/nn/tensor.h"

namespace spirl::nn {

// A trainable tensor. `grad` has value's shape once ZeroGrad() ran; Tape::Backward adds to it.
struct Parameter {
  Parameter() = default;
  Parameter(std::string name, int rows, int cols)
      : name(std::move(name)), value(Matrix::Zero(rows, cols)), grad(Matrix::Zero(rows, cols)) {}

  void ZeroGrad() {
    if (grad.rows() != value.rows() || grad.cols() != value.cols())
      grad.resize(value.rows(), value.cols());
    grad.setZero();
  }

  std::string name;
  Matrix value;
  Matrix grad;
  bool trainable = true;  // frozen parameters keep their value under optimiser steps
};

// Non-owning, ordered view of a model's parameters (order = registration order).
using ParameterList = std::vector<Parameter*>;

void ZeroGrads(const ParameterList& params);
// Total number of scalar values in the list.
long NumValues(const ParameterList& params);
// Copies values from `from` into `to` (names and shapes must match; programmer error otherwise).
void CopyValues(const ParameterList& from, const ParameterList& to);

}  // namespace spirl::nn
