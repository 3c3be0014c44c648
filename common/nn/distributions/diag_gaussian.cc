#include "common/nn/distributions/diag_gaussian.h"

#include <utility>

#include "common/status.h"

namespace spirl::nn {
namespace {

bool SameShape(const Var& a, const Var& b) { return a.rows() == b.rows() && a.cols() == b.cols(); }

// Broadcasts a 1 x batch gradient over `rows` latent dims.
Matrix Spread(const Matrix& row_grad, Eigen::Index rows) { return row_grad.replicate(rows, 1); }

}  // namespace

DiagGaussian DiagGaussian::FromMeanLogStd(const Var& stacked, const LogStdBounds& bounds) {
  SPIRL_CHECK(stacked.rows() % 2 == 0,
              "FromMeanLogStd needs an even row count, got " + std::to_string(stacked.rows()));
  const int latent = stacked.rows() / 2;
  return FromParts(SliceRows(stacked, 0, latent), SliceRows(stacked, latent, latent), bounds);
}

DiagGaussian DiagGaussian::FromParts(const Var& mean, const Var& raw_log_std,
                                     const LogStdBounds& bounds) {
  SPIRL_CHECK(SameShape(mean, raw_log_std), "DiagGaussian mean and log-std shapes differ");
  return DiagGaussian{mean, Clamp(raw_log_std, bounds.lo, bounds.hi)};
}

DiagGaussian DiagGaussian::StandardNormal(Tape& tape, int latent, int batch) {
  return DiagGaussian{tape.Constant(Matrix::Zero(latent, batch)),
                      tape.Constant(Matrix::Zero(latent, batch))};
}

Var DiagGaussian::Std() const { return Exp(log_std); }

Var DiagGaussian::Sample(Tape& tape, Rng* rng) const {
  SPIRL_CHECK(&tape == mean.tape(), "DiagGaussian::Sample on a different tape");
  return SampleWithNoise(rng->NormalMatrix(latent_dim(), batch()));
}

Var DiagGaussian::SampleWithNoise(const Matrix& eps) const {
  SPIRL_CHECK(eps.rows() == latent_dim() && eps.cols() == batch(), "noise shape differs");
  return mean + Std() * tape()->Constant(eps);
}

Var DiagGaussian::LogProb(const Var& x) const {
  SPIRL_CHECK(SameShape(mean, log_std) && SameShape(mean, x), "DiagGaussian::LogProb shapes");
  SPIRL_CHECK(x.tape() == tape() && log_std.tape() == tape(), "DiagGaussian::LogProb across tapes");
  Matrix value = GaussianLogProb(mean.value(), log_std.value(), x.value());
  // Fused backward: with w = (x - mean) / std, d/dx = -w / std, d/dmean = w / std,
  // d/dlog_std = w^2 - 1.
  const Var m = mean;
  const Var s = log_std;
  return tape()->Record(std::move(value), {x, m, s}, [x, m, s](Tape& t, const Var& out) {
    const Matrix g = Spread(out.grad(), x.rows());
    const Eigen::ArrayXXf inv_std = (-s.value().array()).exp();
    const Eigen::ArrayXXf w = (x.value() - m.value()).array() * inv_std;
    const Eigen::ArrayXXf dx = -w * inv_std * g.array();
    if (x.requires_grad()) t.AccumulateGrad(x, dx.matrix());
    if (m.requires_grad()) t.AccumulateGrad(m, (-dx).matrix());
    if (s.requires_grad()) t.AccumulateGrad(s, ((w.square() - 1.0f) * g.array()).matrix());
  });
}

Var DiagGaussian::Entropy() const {
  const float constant = static_cast<float>(0.5 * (1.0 + kLog2Pi)) * latent_dim();
  return AddScalar(SumFeatures(log_std), constant);
}

DiagGaussian DiagGaussian::Detached() const {
  return DiagGaussian{StopGradient(mean), StopGradient(log_std)};
}

Var KlDivergence(const DiagGaussian& q, const DiagGaussian& p) {
  SPIRL_CHECK(
      SameShape(q.mean, q.log_std) && SameShape(q.mean, p.mean) && SameShape(q.mean, p.log_std),
      "KlDivergence shapes differ");
  SPIRL_CHECK(q.tape() == p.tape() && q.log_std.tape() == q.tape() && p.log_std.tape() == q.tape(),
              "KlDivergence across tapes");
  Matrix value = GaussianKl(q.mean.value(), q.log_std.value(), p.mean.value(), p.log_std.value());
  // Per dim: kl = lsp - lsq + (r + d^2) / 2 - 1/2 with r = exp(2 (lsq - lsp)),
  // d = (mq - mp) / sp. Then dkl/dmq = d / sp = -dkl/dmp, dkl/dlsq = r - 1,
  // dkl/dlsp = 1 - r - d^2.
  const Var mq = q.mean, lsq = q.log_std, mp = p.mean, lsp = p.log_std;
  return q.tape()->Record(
      std::move(value), {mq, lsq, mp, lsp}, [mq, lsq, mp, lsp](Tape& t, const Var& out) {
        const Eigen::ArrayXXf g = Spread(out.grad(), mq.rows()).array();
        const Eigen::ArrayXXf inv_sp = (-lsp.value().array()).exp();
        const Eigen::ArrayXXf d = (mq.value() - mp.value()).array() * inv_sp;
        const Eigen::ArrayXXf r = (2.0f * (lsq.value() - lsp.value()).array()).exp();
        const Eigen::ArrayXXf dmq = d * inv_sp * g;
        if (mq.requires_grad()) t.AccumulateGrad(mq, dmq.matrix());
        if (mp.requires_grad()) t.AccumulateGrad(mp, (-dmq).matrix());
        if (lsq.requires_grad()) {
          t.AccumulateGrad(lsq, ((r - 1.0f) * g).matrix());
        }
        if (lsp.requires_grad()) {
          t.AccumulateGrad(lsp, ((1.0f - r - d.square()) * g).matrix());
        }
      });
}

Var KlToStandardNormal(const DiagGaussian& q) {
  // Per dim: (std^2 + mean^2 - 1) / 2 - log_std.
  Var per_dim = 0.5f * (Exp(2.0f * q.log_std) + Square(q.mean) - 1.0f) - q.log_std;
  return SumFeatures(per_dim);
}

}  // namespace spirl::nn
