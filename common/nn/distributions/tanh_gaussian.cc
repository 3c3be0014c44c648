#include "common/nn/distributions/tanh_gaussian.h"

#include <cmath>
#include <utility>

#include "common/status.h"

namespace spirl::nn {

TanhSample TanhGaussian::Sample(Tape& tape, Rng* rng) const {
  const Var u = base.Sample(tape, rng);
  return TanhSample{u, Squash(u)};
}

TanhSample TanhGaussian::SampleWithNoise(const Matrix& eps) const {
  const Var u = base.SampleWithNoise(eps);
  return TanhSample{u, Squash(u)};
}

Var TanhGaussian::Squash(const Var& u) const { return Scale(Tanh(u), scale); }

Var TanhGaussian::LogAbsDetJacobian(const Var& u) const {
  SPIRL_CHECK(scale > 0.0f, "tanh scale must be positive");
  // log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)): no cancellation for large |u|.
  const float log2 = static_cast<float>(std::log(2.0));
  const Var per_dim = 2.0f * (Neg(u) - Softplus(Scale(u, -2.0f)) + log2);
  return AddScalar(SumFeatures(per_dim), std::log(scale) * static_cast<float>(u.rows()));
}

Var TanhGaussian::LogProbFromPreTanh(const Var& u) const {
  return base.LogProb(u) - LogAbsDetJacobian(u);
}

Var TanhGaussian::LogProb(const Var& z) const { return LogProbFromPreTanh(ScaledAtanh(z, scale)); }

Var ScaledAtanh(const Var& z, float scale, float clip) {
  SPIRL_CHECK(scale > 0.0f && clip > 0.0f && clip < 1.0f,
              "ScaledAtanh needs scale > 0, 0 < clip < 1");
  const Matrix y = z.value() / scale;
  Matrix value = y.cwiseMax(-clip).cwiseMin(clip).array().atanh().matrix();
  return z.tape()->Record(std::move(value), {z}, [z, scale, clip](Tape& t, const Var& out) {
    const Eigen::ArrayXXf y = z.value().array() / scale;
    const Eigen::ArrayXXf inside = (y.abs() <= clip).cast<float>();
    // d atanh(z / c) / dz = 1 / (c (1 - (z / c)^2)).
    const Eigen::ArrayXXf dz = inside / (scale * (1.0f - y.square()).max(1e-12f));
    t.AccumulateGrad(z, (out.grad().array() * dz).matrix());
  });
}

}  // namespace spirl::nn
