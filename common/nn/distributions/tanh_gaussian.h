#pragma once
// TanhGaussian: z = scale * tanh(u) with u ~ DiagGaussian (SPiRL executes z = 2 tanh(u)). The
// log-density of z includes the change-of-variables term log|dz/du|, computed in a form that
// stays finite for large |u|. All results are differentiable through the Tape.

#include "common/nn/distributions/diag_gaussian.h"

namespace spirl::nn {

// A sample from a TanhGaussian: the pre-tanh value u and the squashed value z (latent x batch).
struct TanhSample {
  Var u;
  Var z;
};

// The distribution of z = scale * tanh(u), u ~ base (per column, per latent dim).
struct TanhGaussian {
  DiagGaussian base;
  float scale = 2.0f;

  // Reparameterised sample: u = mean + std * eps, z = scale * tanh(u).
  TanhSample Sample(Tape& tape, Rng* rng) const;
  TanhSample SampleWithNoise(const Matrix& eps) const;
  // scale * tanh(u).
  Var Squash(const Var& u) const;
  // scale * tanh(mean): the deterministic action.
  Var Mode() const { return Squash(base.mean); }
  // sum over latent dims of log(scale * (1 - tanh(u)^2)): 1 x batch.
  Var LogAbsDetJacobian(const Var& u) const;
  // log density of z = Squash(u) given the pre-tanh u (exact; prefer this): 1 x batch.
  Var LogProbFromPreTanh(const Var& u) const;
  // log density of a squashed z: inverts with atanh(z / scale), with |z / scale| clipped to
  // 1 - 1e-6 so boundary values stay finite (zero gradient where clipped): 1 x batch.
  Var LogProb(const Var& z) const;
};

// atanh(z / scale), with |z / scale| clipped to `clip` (zero gradient where clipped).
Var ScaledAtanh(const Var& z, float scale, float clip = 1.0f - 1e-6f);

}  // namespace spirl::nn
