#pragma once
// Differentiable ops on Tape Vars (features x batch matrices). Each op records its value
// and a hand-written backward pass; every op has a finite-difference gradient test in
// tests/common/ops_gradient_test.cc.
//
// Broadcasting (Add, Sub, Mul, Div, Min, Max): the second operand may have the first's shape,
// be a column (rows x 1, same for every sample), a row (1 x cols, one value per sample) or a
// 1 x 1 scalar.

#include <vector>

#include "common/nn/tape.h"

namespace spirl::nn {

// --- linear algebra ---
Var MatMul(const Var& a, const Var& b);                   // a * b
Var Affine(const Var& w, const Var& x, const Var& bias);  // w x + bias (bias: out x 1)
Var Affine(const Var& w, const Var& x);                   // w x
// base + w x in one node (the recurrent half of an LSTM step).
Var AddMatMul(const Var& base, const Var& w, const Var& x);

// --- broadcasting arithmetic ---
Var Add(const Var& a, const Var& b);
Var Sub(const Var& a, const Var& b);
Var Mul(const Var& a, const Var& b);   // elementwise
Var Div(const Var& a, const Var& b);   // elementwise
Var Min(const Var& a, const Var& b);   // elementwise; gradient to the smaller (ties: to a)
Var Max(const Var& a, const Var& b);   // elementwise; gradient to the larger (ties: to a)
Var Scale(const Var& a, float s);      // s * a
Var AddScalar(const Var& a, float s);  // a + s
Var Neg(const Var& a);

// --- elementwise nonlinearities ---
Var Relu(const Var& x);
Var LeakyRelu(const Var& x, float negative_slope);
Var Tanh(const Var& x);
Var Sigmoid(const Var& x);
Var Exp(const Var& x);
Var Log(const Var& x);
Var Square(const Var& x);
Var Softplus(const Var& x);                   // log(1 + e^x), stable for large |x|
Var Clamp(const Var& x, float lo, float hi);  // gradient 0 where clamped (as torch.clamp)

// --- structure ---
Var ConcatRows(const std::vector<Var>& parts);  // stack features; equal column counts
Var SliceRows(const Var& x, int start, int count);
Var ConcatCols(const std::vector<Var>& parts);  // stack samples; equal row counts
Var SliceCols(const Var& x, int start, int count);
Var StopGradient(const Var& x);  // same value, no gradient flows back

// --- reductions ---
Var Sum(const Var& x);                // 1 x 1
Var Mean(const Var& x);               // 1 x 1
Var SumFeatures(const Var& x);        // 1 x cols: per-sample sum over rows
Var MeanFeatures(const Var& x);       // 1 x cols
Var SumBatch(const Var& x);           // rows x 1: per-feature sum over samples
Var MeanBatch(const Var& x);          // rows x 1
Var LogSumExpFeatures(const Var& x);  // 1 x cols: log sum_i exp(x_i), per sample, stable

// --- losses ---
Var MseLoss(const Var& prediction, const Var& target);  // mean over all entries of (p - t)^2

// Operator sugar for the broadcasting arithmetic above (`*` is elementwise, like Mul).
inline Var operator+(const Var& a, const Var& b) { return Add(a, b); }
inline Var operator-(const Var& a, const Var& b) { return Sub(a, b); }
inline Var operator*(const Var& a, const Var& b) { return Mul(a, b); }
inline Var operator-(const Var& a) { return Neg(a); }
inline Var operator*(float s, const Var& a) { return Scale(a, s); }
inline Var operator*(const Var& a, float s) { return Scale(a, s); }
inline Var operator+(const Var& a, float s) { return AddScalar(a, s); }
inline Var operator-(const Var& a, float s) { return AddScalar(a, -s); }

}  // namespace spirl::nn
