#include "common/nn/lstm_cell.h"

#include "common/nn/init.h"
#include "common/status.h"

namespace spirl::nn {

LstmCell::LstmCell(const std::string& name, int input_size, int hidden_size, Rng* rng)
    : w_input_(JoinName(name, "w_input"), 4 * hidden_size, input_size),
      w_hidden_(JoinName(name, "w_hidden"), 4 * hidden_size, hidden_size),
      bias_(JoinName(name, "bias"), 4 * hidden_size, 1) {
  XavierNormal(&w_input_, rng);
  XavierNormal(&w_hidden_, rng);
  bias_.value.middleRows(hidden_size, hidden_size).setOnes();  // forget gate
}

LstmState LstmCell::ZeroState(Tape& tape, int batch) const {
  return {tape.Constant(Matrix::Zero(hidden_size(), batch)), tape.Constant(Matrix::Zero(hidden_size(), batch))};
}

LstmState LstmCell::Step(Tape& tape, const Var& x, const LstmState& state) {
  const int h = hidden_size();
  SPIRL_CHECK(x.rows() == input_size(), w_input_.name + ": wrong input size");
  SPIRL_CHECK(state.h.rows() == h && state.c.rows() == h, w_input_.name + ": wrong state size");
  Var gates = Add(Affine(tape.Param(&w_input_), x, tape.Param(&bias_)),
                  MatMul(tape.Param(&w_hidden_), state.h));
  Var i = Sigmoid(SliceRows(gates, 0, h));
  Var f = Sigmoid(SliceRows(gates, h, h));
  Var g = Tanh(SliceRows(gates, 2 * h, h));
  Var o = Sigmoid(SliceRows(gates, 3 * h, h));
  Var c = Add(Mul(f, state.c), Mul(i, g));
  Var hidden = Mul(o, Tanh(c));
  return {hidden, c};
}

void LstmCell::CollectParameters(ParameterList* out) {
  out->push_back(&w_input_);
  out->push_back(&w_hidden_);
  out->push_back(&bias_);
}

}  // namespace spirl::nn
