#pragma once
// LstmCell: one LSTM step with PyTorch's gate order (input, forget, cell, output) and one
// combined bias; the forget-gate bias starts at 1 (as the SPiRL reference). Unroll by
// calling a Step function in a loop; every step stays on the tape, so Backward runs BPTT.
//
// Speed (the LSTMs dominate skill pretraining): a step is one fused tape node (recurrent
// product, gate nonlinearities, state update, hand-written backward); a zero initial state
// skips its products; and an input that is itself a Linear of a narrow vector u (an action,
// [action, z]) is folded into the gates as (W_ih W_pre) u, computed once per unroll.

#include <string>

#include "common/nn/module.h"
#include "common/nn/ops.h"
#include "common/nn/random.h"

namespace spirl::nn {

// Hidden and cell state, each hidden x batch. `zero` marks the all-zero initial state.
struct LstmState {
  Var h;
  Var c;
  bool zero = false;
};

// The input path W_ih (W_pre u + b_pre) + b folded into one narrow affine map of u.
struct FoldedLstmInput {
  Var weight;  // 4H x k: W_ih W_pre
  Var bias;    // 4H x 1: W_ih b_pre + b
};

// A single LSTM cell; weights Xavier-normal, biases zero except the forget gate's (1).
class LstmCell : public Module {
 public:
  LstmCell(const std::string& name, int input_size, int hidden_size, Rng* rng);

  LstmState ZeroState(Tape& tape, int batch) const;
  // One step on input x (input_size x batch).
  LstmState Step(Tape& tape, const Var& x, const LstmState& state);
  // One step on precomputed input gates W_ih x + b: columns [col, col + batch) of
  // `input_gates` (4H x N), so all steps' input gates can come from one product.
  LstmState StepFromInputGates(Tape& tape, const Var& input_gates, int col, int batch,
                               const LstmState& state);
  // Folds a preceding Linear (w_pre: input_size x k, b_pre) into the input path; then
  // Affine(folded.weight, u, folded.bias) are the input gates for narrow inputs u.
  FoldedLstmInput FoldInput(Tape& tape, const Var& w_pre, const Var& b_pre);
  void CollectParameters(ParameterList* out) override;

  int input_size() const { return static_cast<int>(w_input_.value.cols()); }
  int hidden_size() const { return static_cast<int>(w_hidden_.value.cols()); }

 private:
  Parameter w_input_;   // 4H x input
  Parameter w_hidden_;  // 4H x H
  Parameter bias_;      // 4H x 1
};

// The fused step, exposed for gradient tests: gates = input_gates[:, col:col+B] + w_hidden h
// (h, c from `state`; skipped when state.zero), returns [h'; c'] stacked (2H x B).
Var LstmStepOp(const Var& input_gates, int col, int batch, const Var& w_hidden,
               const LstmState& state);

}  // namespace spirl::nn
