#include "common/nn/ops.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/status.h"

namespace spirl::nn {
namespace {

std::string ShapeString(const Matrix& m) {
  return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
}

// How the second operand of a broadcasting op is laid out relative to the first.
enum class Broadcast { kSame, kColumn, kRow, kScalar };

Broadcast BroadcastKind(const Matrix& a, const Matrix& b, const char* op) {
  if (b.rows() == a.rows() && b.cols() == a.cols()) return Broadcast::kSame;
  if (b.rows() == 1 && b.cols() == 1) return Broadcast::kScalar;
  if (b.rows() == a.rows() && b.cols() == 1) return Broadcast::kColumn;
  if (b.rows() == 1 && b.cols() == a.cols()) return Broadcast::kRow;
  CheckFailed(__FILE__, __LINE__, op,
              "cannot broadcast " + ShapeString(b) + " against " + ShapeString(a));
}

// b expanded to a's shape.
Matrix Expand(const Matrix& b, Broadcast kind, Eigen::Index rows, Eigen::Index cols) {
  switch (kind) {
    case Broadcast::kSame:
      return b;
    case Broadcast::kScalar:
      return Matrix::Constant(rows, cols, b(0, 0));
    case Broadcast::kColumn:
      return b.replicate(1, cols);
    case Broadcast::kRow:
      return b.replicate(rows, 1);
  }
  return b;
}

// Sums a full-shape gradient back down to the broadcast operand's shape.
Matrix Reduce(const Matrix& g, Broadcast kind) {
  switch (kind) {
    case Broadcast::kSame:
      return g;
    case Broadcast::kScalar:
      return Matrix::Constant(1, 1, g.sum());
    case Broadcast::kColumn:
      return g.rowwise().sum();
    case Broadcast::kRow:
      return g.colwise().sum();
  }
  return g;
}

// Records y = f(x) elementwise with dy/dx = df(x, y).
template <typename F, typename DF>
Var Unary(const Var& x, F f, DF df) {
  Matrix y = x.value().unaryExpr(f);
  return x.tape()->Record(std::move(y), {x}, [x, df](Tape& t, const Var& out) {
    t.AccumulateGrad(x, out.grad().cwiseProduct(x.value().binaryExpr(out.value(), df)));
  });
}

}  // namespace

// --- linear algebra ---

Var MatMul(const Var& a, const Var& b) {
  SPIRL_CHECK(a.cols() == b.rows(),
              "MatMul " + ShapeString(a.value()) + " * " + ShapeString(b.value()));
  Matrix y;
  y.noalias() = a.value() * b.value();
  return a.tape()->Record(std::move(y), {a, b}, [a, b](Tape& t, const Var& out) {
    if (a.requires_grad()) t.AccumulateGrad(a, out.grad() * b.value().transpose());
    if (b.requires_grad()) t.AccumulateGrad(b, a.value().transpose() * out.grad());
  });
}

Var Affine(const Var& w, const Var& x, const Var& bias) {
  SPIRL_CHECK(w.cols() == x.rows(),
              "Affine weight " + ShapeString(w.value()) + " input " + ShapeString(x.value()));
  SPIRL_CHECK(bias.rows() == w.rows() && bias.cols() == 1, "Affine bias must be out x 1");
  Matrix y;
  y.noalias() = w.value() * x.value();
  y.colwise() += bias.value().col(0);
  return w.tape()->Record(std::move(y), {w, x, bias}, [w, x, bias](Tape& t, const Var& out) {
    const Matrix& g = out.grad();
    if (w.requires_grad()) t.AccumulateGrad(w, g * x.value().transpose());
    if (x.requires_grad()) t.AccumulateGrad(x, w.value().transpose() * g);
    if (bias.requires_grad()) t.AccumulateGrad(bias, g.rowwise().sum());
  });
}

Var Affine(const Var& w, const Var& x) {
  SPIRL_CHECK(w.cols() == x.rows(),
              "Affine weight " + ShapeString(w.value()) + " input " + ShapeString(x.value()));
  Matrix y;
  y.noalias() = w.value() * x.value();
  return w.tape()->Record(std::move(y), {w, x}, [w, x](Tape& t, const Var& out) {
    const Matrix& g = out.grad();
    if (w.requires_grad()) t.AccumulateGrad(w, g * x.value().transpose());
    if (x.requires_grad()) t.AccumulateGrad(x, w.value().transpose() * g);
  });
}

// --- broadcasting arithmetic ---

namespace {
// a + sign * b with b broadcast to a's shape, without materialising the expansion.
Matrix AddBroadcast(const Matrix& a, const Matrix& b, Broadcast kind, float sign) {
  Matrix y = a;
  switch (kind) {
    case Broadcast::kSame:
      y.noalias() += sign * b;
      break;
    case Broadcast::kScalar:
      y.array() += sign * b(0, 0);
      break;
    case Broadcast::kColumn:
      y.colwise() += sign * b.col(0);
      break;
    case Broadcast::kRow:
      y.rowwise() += sign * b.row(0);
      break;
  }
  return y;
}
}  // namespace

Var Add(const Var& a, const Var& b) {
  const Broadcast kind = BroadcastKind(a.value(), b.value(), "Add");
  return a.tape()->Record(AddBroadcast(a.value(), b.value(), kind, 1.0f), {a, b},
                          [a, b, kind](Tape& t, const Var& out) {
                            t.AccumulateGrad(a, out.grad());
                            if (b.requires_grad()) {
                              if (kind == Broadcast::kSame) {
                                t.AccumulateGrad(b, out.grad());
                              } else {
                                t.AccumulateGrad(b, Reduce(out.grad(), kind));
                              }
                            }
                          });
}

Var Sub(const Var& a, const Var& b) {
  const Broadcast kind = BroadcastKind(a.value(), b.value(), "Sub");
  return a.tape()->Record(AddBroadcast(a.value(), b.value(), kind, -1.0f), {a, b},
                          [a, b, kind](Tape& t, const Var& out) {
                            t.AccumulateGrad(a, out.grad());
                            if (b.requires_grad()) {
                              if (kind == Broadcast::kSame) {
                                t.AccumulateGrad(b, -out.grad());
                              } else {
                                t.AccumulateGrad(b, -Reduce(out.grad(), kind));
                              }
                            }
                          });
}

Var AddMatMul(const Var& base, const Var& w, const Var& x) {
  SPIRL_CHECK(w.cols() == x.rows() && base.rows() == w.rows() && base.cols() == x.cols(),
              "AddMatMul base " + ShapeString(base.value()) + " + " + ShapeString(w.value()) +
                  " * " + ShapeString(x.value()));
  Matrix y = base.value();
  y.noalias() += w.value() * x.value();
  return base.tape()->Record(std::move(y), {base, w, x}, [base, w, x](Tape& t, const Var& out) {
    t.AccumulateGrad(base, out.grad());
    if (w.requires_grad()) t.AccumulateGrad(w, out.grad() * x.value().transpose());
    if (x.requires_grad()) t.AccumulateGrad(x, w.value().transpose() * out.grad());
  });
}

Var Mul(const Var& a, const Var& b) {
  const Broadcast kind = BroadcastKind(a.value(), b.value(), "Mul");
  Matrix bx = Expand(b.value(), kind, a.rows(), a.cols());
  Matrix y = a.value().cwiseProduct(bx);
  return a.tape()->Record(std::move(y), {a, b},
                          [a, b, kind, bx = std::move(bx)](Tape& t, const Var& out) {
                            if (a.requires_grad()) t.AccumulateGrad(a, out.grad().cwiseProduct(bx));
                            if (b.requires_grad())
                              t.AccumulateGrad(b, Reduce(out.grad().cwiseProduct(a.value()), kind));
                          });
}

Var Div(const Var& a, const Var& b) {
  const Broadcast kind = BroadcastKind(a.value(), b.value(), "Div");
  Matrix bx = Expand(b.value(), kind, a.rows(), a.cols());
  Matrix y = a.value().cwiseQuotient(bx);
  return a.tape()->Record(std::move(y), {a, b},
                          [a, b, kind, bx = std::move(bx)](Tape& t, const Var& out) {
                            if (a.requires_grad())
                              t.AccumulateGrad(a, out.grad().cwiseQuotient(bx));
                            if (b.requires_grad()) {
                              // d(a/b)/db = -a / b^2 = -y / b
                              Matrix gb = -out.grad().cwiseProduct(out.value()).cwiseQuotient(bx);
                              t.AccumulateGrad(b, Reduce(gb, kind));
                            }
                          });
}

namespace {
Var MinOrMax(const Var& a, const Var& b, bool take_min) {
  const Broadcast kind = BroadcastKind(a.value(), b.value(), take_min ? "Min" : "Max");
  Matrix bx = Expand(b.value(), kind, a.rows(), a.cols());
  // mask = 1 where a is chosen.
  Matrix mask;
  if (take_min) {
    mask = (a.value().array() <= bx.array()).cast<float>().matrix();
  } else {
    mask = (a.value().array() >= bx.array()).cast<float>().matrix();
  }
  Matrix y = mask.cwiseProduct(a.value()) + (1.0f - mask.array()).matrix().cwiseProduct(bx);
  return a.tape()->Record(
      std::move(y), {a, b}, [a, b, kind, mask = std::move(mask)](Tape& t, const Var& out) {
        if (a.requires_grad()) t.AccumulateGrad(a, out.grad().cwiseProduct(mask));
        if (b.requires_grad()) {
          t.AccumulateGrad(b,
                           Reduce(out.grad().cwiseProduct((1.0f - mask.array()).matrix()), kind));
        }
      });
}
}  // namespace

Var Min(const Var& a, const Var& b) { return MinOrMax(a, b, /*take_min=*/true); }
Var Max(const Var& a, const Var& b) { return MinOrMax(a, b, /*take_min=*/false); }

Var Scale(const Var& a, float s) {
  return a.tape()->Record(a.value() * s, {a},
                          [a, s](Tape& t, const Var& out) { t.AccumulateGrad(a, out.grad() * s); });
}

Var AddScalar(const Var& a, float s) {
  return a.tape()->Record(a.value().array() + s, {a},
                          [a](Tape& t, const Var& out) { t.AccumulateGrad(a, out.grad()); });
}

Var Neg(const Var& a) { return Scale(a, -1.0f); }

// --- elementwise nonlinearities ---

// Piecewise-linear activations are plain loops in forms GCC vectorises (checked with
// -fopt-info-vec); Eigen 3.4's select() and some ternary forms stay scalar and branchy,
// which cost ~30% of an MLP step.
namespace {
void ReluForward(const float* __restrict x, float* __restrict y, Eigen::Index n) {
  for (Eigen::Index i = 0; i < n; ++i) y[i] = std::max(x[i], 0.0f);
}
void ReluBackward(const float* __restrict x, const float* __restrict g, float* __restrict dx,
                  Eigen::Index n) {
  for (Eigen::Index i = 0; i < n; ++i) dx[i] = x[i] > 0.0f ? g[i] : 0.0f;
}
void LeakyReluForward(const float* __restrict x, float* __restrict y, Eigen::Index n, float slope) {
  for (Eigen::Index i = 0; i < n; ++i) y[i] = std::max(x[i], 0.0f) + slope * std::min(x[i], 0.0f);
}
void LeakyReluBackward(const float* __restrict x, const float* __restrict g, float* __restrict dx,
                       Eigen::Index n, float slope) {
  for (Eigen::Index i = 0; i < n; ++i) {
    const float m = x[i] > 0.0f ? 1.0f : slope;
    dx[i] = g[i] * m;
  }
}
void ClampForward(const float* __restrict x, float* __restrict y, Eigen::Index n, float lo,
                  float hi) {
  for (Eigen::Index i = 0; i < n; ++i) y[i] = std::min(std::max(x[i], lo), hi);
}
void ClampBackward(const float* __restrict x, const float* __restrict g, float* __restrict dx,
                   Eigen::Index n, float lo, float hi) {
  for (Eigen::Index i = 0; i < n; ++i) {
    const float m = (x[i] >= lo && x[i] <= hi) ? 1.0f : 0.0f;
    dx[i] = g[i] * m;
  }
}
Matrix SameShape(const Matrix& x) { return Matrix(x.rows(), x.cols()); }
}  // namespace

Var Relu(const Var& x) {
  Matrix y = SameShape(x.value());
  ReluForward(x.value().data(), y.data(), y.size());
  return x.tape()->Record(std::move(y), {x}, [x](Tape& t, const Var& out) {
    Matrix dx = SameShape(x.value());
    ReluBackward(x.value().data(), out.grad().data(), dx.data(), dx.size());
    t.AccumulateGrad(x, std::move(dx));
  });
}

Var LeakyRelu(const Var& x, float slope) {
  Matrix y = SameShape(x.value());
  LeakyReluForward(x.value().data(), y.data(), y.size(), slope);
  return x.tape()->Record(std::move(y), {x}, [x, slope](Tape& t, const Var& out) {
    Matrix dx = SameShape(x.value());
    LeakyReluBackward(x.value().data(), out.grad().data(), dx.data(), dx.size(), slope);
    t.AccumulateGrad(x, std::move(dx));
  });
}

Var Tanh(const Var& x) {
  Matrix y = x.value().array().tanh();
  return x.tape()->Record(std::move(y), {x}, [x](Tape& t, const Var& out) {
    t.AccumulateGrad(x, out.grad().cwiseProduct((1.0f - out.value().array().square()).matrix()));
  });
}

Var Sigmoid(const Var& x) {
  Matrix y = x.value().array().logistic();
  return x.tape()->Record(std::move(y), {x}, [x](Tape& t, const Var& out) {
    const auto& s = out.value().array();
    t.AccumulateGrad(x, (out.grad().array() * s * (1.0f - s)).matrix());
  });
}

Var Exp(const Var& x) {
  Matrix y = x.value().array().exp();
  return x.tape()->Record(std::move(y), {x}, [x](Tape& t, const Var& out) {
    t.AccumulateGrad(x, out.grad().cwiseProduct(out.value()));
  });
}

Var Log(const Var& x) {
  Matrix y = x.value().array().log();
  return x.tape()->Record(std::move(y), {x}, [x](Tape& t, const Var& out) {
    t.AccumulateGrad(x, out.grad().cwiseQuotient(x.value()));
  });
}

Var Square(const Var& x) {
  Matrix y = x.value().array().square();
  return x.tape()->Record(std::move(y), {x}, [x](Tape& t, const Var& out) {
    t.AccumulateGrad(x, 2.0f * out.grad().cwiseProduct(x.value()));
  });
}

Var Softplus(const Var& x) {
  return Unary(
      x, [](float v) { return v > 20.0f ? v : std::log1p(std::exp(v)); },
      [](float v, float) { return 1.0f / (1.0f + std::exp(-v)); });
}

Var Clamp(const Var& x, float lo, float hi) {
  SPIRL_CHECK(lo <= hi, "Clamp needs lo <= hi");
  Matrix y = SameShape(x.value());
  ClampForward(x.value().data(), y.data(), y.size(), lo, hi);
  return x.tape()->Record(std::move(y), {x}, [x, lo, hi](Tape& t, const Var& out) {
    Matrix dx = SameShape(x.value());
    ClampBackward(x.value().data(), out.grad().data(), dx.data(), dx.size(), lo, hi);
    t.AccumulateGrad(x, std::move(dx));
  });
}

// --- structure ---

Var ConcatRows(const std::vector<Var>& parts) {
  SPIRL_CHECK(!parts.empty(), "ConcatRows of nothing");
  Eigen::Index rows = 0;
  const Eigen::Index cols = parts[0].cols();
  for (const Var& p : parts) {
    SPIRL_CHECK(p.cols() == cols, "ConcatRows parts differ in column count");
    rows += p.rows();
  }
  Matrix y(rows, cols);
  Eigen::Index r = 0;
  for (const Var& p : parts) {
    y.middleRows(r, p.rows()) = p.value();
    r += p.rows();
  }
  return parts[0].tape()->Record(std::move(y), parts, [parts](Tape& t, const Var& out) {
    Eigen::Index r = 0;
    for (const Var& p : parts) {
      if (p.requires_grad()) t.AccumulateGrad(p, out.grad().middleRows(r, p.rows()));
      r += p.rows();
    }
  });
}

Var SliceRows(const Var& x, int start, int count) {
  SPIRL_CHECK(start >= 0 && count >= 0 && start + count <= x.rows(), "SliceRows out of range");
  Matrix y = x.value().middleRows(start, count);
  return x.tape()->Record(std::move(y), {x}, [x, start](Tape& t, const Var& out) {
    t.AccumulateGradBlock(x, start, 0, out.grad());
  });
}

Var ConcatCols(const std::vector<Var>& parts) {
  SPIRL_CHECK(!parts.empty(), "ConcatCols of nothing");
  Eigen::Index cols = 0;
  const Eigen::Index rows = parts[0].rows();
  for (const Var& p : parts) {
    SPIRL_CHECK(p.rows() == rows, "ConcatCols parts differ in row count");
    cols += p.cols();
  }
  Matrix y(rows, cols);
  Eigen::Index c = 0;
  for (const Var& p : parts) {
    y.middleCols(c, p.cols()) = p.value();
    c += p.cols();
  }
  return parts[0].tape()->Record(std::move(y), parts, [parts](Tape& t, const Var& out) {
    Eigen::Index c = 0;
    for (const Var& p : parts) {
      if (p.requires_grad()) t.AccumulateGrad(p, out.grad().middleCols(c, p.cols()));
      c += p.cols();
    }
  });
}

Var SliceCols(const Var& x, int start, int count) {
  SPIRL_CHECK(start >= 0 && count >= 0 && start + count <= x.cols(), "SliceCols out of range");
  Matrix y = x.value().middleCols(start, count);
  return x.tape()->Record(std::move(y), {x}, [x, start](Tape& t, const Var& out) {
    t.AccumulateGradBlock(x, 0, start, out.grad());
  });
}

Var StopGradient(const Var& x) { return x.tape()->Constant(x.value()); }

// --- reductions ---

Var Sum(const Var& x) {
  return x.tape()->Record(
      Matrix::Constant(1, 1, x.value().sum()), {x}, [x](Tape& t, const Var& out) {
        t.AccumulateGrad(x, Matrix::Constant(x.rows(), x.cols(), out.grad()(0, 0)));
      });
}

Var Mean(const Var& x) {
  const float n = static_cast<float>(x.value().size());
  return x.tape()->Record(
      Matrix::Constant(1, 1, x.value().sum() / n), {x}, [x, n](Tape& t, const Var& out) {
        t.AccumulateGrad(x, Matrix::Constant(x.rows(), x.cols(), out.grad()(0, 0) / n));
      });
}

Var SumFeatures(const Var& x) {
  Matrix y = x.value().colwise().sum();
  return x.tape()->Record(std::move(y), {x}, [x](Tape& t, const Var& out) {
    t.AccumulateGrad(x, out.grad().replicate(x.rows(), 1));
  });
}

Var MeanFeatures(const Var& x) {
  return Scale(SumFeatures(x), 1.0f / static_cast<float>(x.rows()));
}

Var SumBatch(const Var& x) {
  Matrix y = x.value().rowwise().sum();
  return x.tape()->Record(std::move(y), {x}, [x](Tape& t, const Var& out) {
    t.AccumulateGrad(x, out.grad().replicate(1, x.cols()));
  });
}

Var MeanBatch(const Var& x) { return Scale(SumBatch(x), 1.0f / static_cast<float>(x.cols())); }

Var LogSumExpFeatures(const Var& x) {
  RowVector max = x.value().colwise().maxCoeff();
  Matrix shifted = x.value() - max.replicate(x.rows(), 1);
  Matrix e = shifted.array().exp();
  RowVector s = e.colwise().sum();
  Matrix y = (s.array().log() + max.array()).matrix();
  Matrix softmax = e.array().rowwise() / s.array();
  return x.tape()->Record(
      std::move(y), {x}, [x, softmax = std::move(softmax)](Tape& t, const Var& out) {
        t.AccumulateGrad(x, softmax.cwiseProduct(out.grad().replicate(x.rows(), 1)));
      });
}

// --- losses ---

Var MseLoss(const Var& prediction, const Var& target) {
  SPIRL_CHECK(prediction.rows() == target.rows() && prediction.cols() == target.cols(),
              "MseLoss shapes differ");
  return Mean(Square(Sub(prediction, target)));
}

}  // namespace spirl::nn
