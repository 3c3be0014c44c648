#pragma once
// Finite-difference gradient checking for tape programs. The program maps input matrices to
// a scalar; the checker compares Tape::Backward's gradients with central differences of
// that scalar, computed in double from float evaluations.

#include <functional>
#include <string>
#include <vector>

#include "common/nn/tape.h"

namespace spirl::nn {

struct GradientCheckOptions {
  float step = 1e-2f;  // central-difference step
  double relative_tolerance = 2e-2;
  double absolute_tolerance = 2e-3;
};

// Worst disagreement found, for test messages.
struct GradientCheckResult {
  bool ok = true;
  double max_abs_error = 0.0;
  std::string worst;  // "input 1 (3, 0): analytic 0.12 numeric 0.57"
};

// A differentiable program: builds its output on `tape` from `inputs` (one per matrix) and
// returns a node of any shape; the checker reduces it to a scalar with fixed random weights.
using TapeProgram = std::function<Var(Tape& tape, const std::vector<Var>& inputs)>;

GradientCheckResult CheckGradients(const TapeProgram& program, const std::vector<Matrix>& inputs,
                                   const GradientCheckOptions& options = {});

// Same for a program whose differentiable leaves are Parameters (whole networks):
// compares Parameter::grad with finite differences of every parameter value.
using ParameterProgram = std::function<Var(Tape& tape)>;
GradientCheckResult CheckParameterGradients(const ParameterProgram& program,
                                            const ParameterList& params,
                                            const GradientCheckOptions& options = {});

}  // namespace spirl::nn
