#pragma once
// LstmCell: one LSTM step with PyTorch's gate order (input, forget, cell, output) and one
// combined bias; the forget-gate bias starts at 1 (as the SPiRL reference). Unroll by
// calling Step in a loop; every step's nodes stay on the tape, so Backward runs BPTT.

#include <string>

#include "common/nn/module.h"
#include "common/nn/ops.h"
#include "common/nn/random.h"

namespace spirl::nn {

// Hidden and cell state, each hidden x batch.
struct LstmState {
  Var h;
  Var c;
};

// A single LSTM cell; weights Xavier-normal, biases zero except the forget gate's (1).
class LstmCell : public Module {
 public:
  LstmCell(const std::string& name, int input_size, int hidden_size, Rng* rng);

  LstmState ZeroState(Tape& tape, int batch) const;
  LstmState Step(Tape& tape, const Var& x, const LstmState& state);
  void CollectParameters(ParameterList* out) override;

  int input_size() const { return static_cast<int>(w_input_.value.cols()); }
  int hidden_size() const { return static_cast<int>(w_hidden_.value.cols()); }

 private:
  Parameter w_input_;   // 4H x input
  Parameter w_hidden_;  // 4H x H
  Parameter bias_;      // 4H x 1
};

}  // namespace spirl::nn
