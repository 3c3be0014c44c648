#include "common/nn/lstm_cell.h"

#include "common/nn/init.h"
#include "common/status.h"

namespace spirl::nn {

Var LstmStepOp(const Var& input_gates, int col, int batch, const Var& w_hidden,
               const LstmState& state) {
  const Eigen::Index h = w_hidden.cols();
  SPIRL_CHECK(input_gates.rows() == 4 * h && w_hidden.rows() == 4 * h, "LSTM gates need 4H rows");
  SPIRL_CHECK(col >= 0 && col + batch <= input_gates.cols(),
              "LSTM input-gate columns out of range");
  const bool zero = state.zero;
  SPIRL_CHECK(zero || (state.h.rows() == h && state.c.rows() == h && state.h.cols() == batch),
              "LSTM state shape");

  // Activated gates [i; f; g; o].
  Matrix act = input_gates.value().middleCols(col, batch);
  if (!zero) act.noalias() += w_hidden.value() * state.h.value();
  act.topRows(2 * h) = act.topRows(2 * h).array().logistic();
  act.middleRows(2 * h, h) = act.middleRows(2 * h, h).array().tanh();
  act.bottomRows(h) = act.bottomRows(h).array().logistic();
  Matrix out(2 * h, batch);
  auto c = out.bottomRows(h);
  c = act.topRows(h).cwiseProduct(act.middleRows(2 * h, h));
  if (!zero) c.noalias() += act.middleRows(h, h).cwiseProduct(state.c.value());
  Matrix tanh_c = c.array().tanh();
  out.topRows(h) = act.bottomRows(h).cwiseProduct(tanh_c);

  std::vector<Var> inputs = {input_gates, w_hidden};
  if (!zero) {
    inputs.push_back(state.h);
    inputs.push_back(state.c);
  }
  return input_gates.tape()->Record(
      std::move(out), inputs,
      [input_gates, col, w_hidden, state, zero, h, act = std::move(act),
       tanh_c = std::move(tanh_c)](Tape& t, const Var& node) {
        const Matrix& g = node.grad();
        const auto dh = g.topRows(h).array();
        const auto a_i = act.topRows(h).array();
        const auto a_f = act.middleRows(h, h).array();
        const auto a_g = act.middleRows(2 * h, h).array();
        const auto a_o = act.bottomRows(h).array();
        // Total gradient reaching c: from c' directly and through h' = o tanh(c').
        const Eigen::ArrayXXf dc =
            g.bottomRows(h).array() + dh * a_o * (1.0f - tanh_c.array().square());
        Matrix d_pre(4 * h, g.cols());
        d_pre.topRows(h) = (dc * a_g * a_i * (1.0f - a_i)).matrix();
        if (zero) {
          d_pre.middleRows(h, h).setZero();
        } else {
          d_pre.middleRows(h, h) = (dc * state.c.value().array() * a_f * (1.0f - a_f)).matrix();
        }
        d_pre.middleRows(2 * h, h) = (dc * a_i * (1.0f - a_g.square())).matrix();
        d_pre.bottomRows(h) = (dh * tanh_c.array() * a_o * (1.0f - a_o)).matrix();
        if (!zero) {
          if (w_hidden.requires_grad())
            t.AccumulateGrad(w_hidden, d_pre * state.h.value().transpose());
          if (state.h.requires_grad())
            t.AccumulateGrad(state.h, w_hidden.value().transpose() * d_pre);
          if (state.c.requires_grad()) t.AccumulateGrad(state.c, (dc * a_f).matrix());
        }
        if (input_gates.requires_grad()) {
          if (col == 0 && g.cols() == input_gates.cols()) {
            t.AccumulateGrad(input_gates, std::move(d_pre));
          } else {
            t.AccumulateGradBlock(input_gates, 0, col, d_pre);
          }
        }
      });
}

LstmCell::LstmCell(const std::string& name, int input_size, int hidden_size, Rng* rng)
    : w_input_(JoinName(name, "w_input"), 4 * hidden_size, input_size),
      w_hidden_(JoinName(name, "w_hidden"), 4 * hidden_size, hidden_size),
      bias_(JoinName(name, "bias"), 4 * hidden_size, 1) {
  XavierNormal(&w_input_, rng);
  XavierNormal(&w_hidden_, rng);
  bias_.value.middleRows(hidden_size, hidden_size).setOnes();  // forget gate
}

LstmState LstmCell::ZeroState(Tape& tape, int batch) const {
  return {tape.Constant(Matrix::Zero(hidden_size(), batch)),
          tape.Constant(Matrix::Zero(hidden_size(), batch)),
          /*zero=*/true};
}

LstmState LstmCell::Step(Tape& tape, const Var& x, const LstmState& state) {
  SPIRL_CHECK(x.rows() == input_size(), w_input_.name + ": wrong input size");
  return StepFromInputGates(tape, Affine(tape.Param(&w_input_), x, tape.Param(&bias_)), 0, x.cols(),
                            state);
}

FoldedLstmInput LstmCell::FoldInput(Tape& tape, const Var& w_pre, const Var& b_pre) {
  SPIRL_CHECK(w_pre.rows() == input_size(),
              w_input_.name + ": pre-projection output size != LSTM input size");
  Var w_ih = tape.Param(&w_input_);
  return {MatMul(w_ih, w_pre), Add(MatMul(w_ih, b_pre), tape.Param(&bias_))};
}

LstmState LstmCell::StepFromInputGates(Tape& tape, const Var& input_gates, int col, int batch,
                                       const LstmState& state) {
  const int h = hidden_size();
  Var stacked = LstmStepOp(input_gates, col, batch, tape.Param(&w_hidden_), state);
  return {SliceRows(stacked, 0, h), SliceRows(stacked, h, h), /*zero=*/false};
}

void LstmCell::CollectParameters(ParameterList* out) {
  out->push_back(&w_input_);
  out->push_back(&w_hidden_);
  out->push_back(&bias_);
}

}  // namespace spirl::nn
