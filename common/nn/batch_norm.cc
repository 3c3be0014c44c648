#include "common/nn/batch_norm.h"

#include "common/status.h"

namespace spirl::nn {

BatchNorm1d::BatchNorm1d(const std::string& name, int features, float eps, float momentum)
    : eps_(eps),
      momentum_(momentum),
      gamma_(JoinName(name, "gamma"), features, 1),
      beta_(JoinName(name, "beta"), features, 1),
      running_mean_(JoinName(name, "running_mean"), features, 1),
      running_var_(JoinName(name, "running_var"), features, 1) {
  gamma_.value.setOnes();
  running_var_.value.setOnes();
  running_mean_.trainable = false;
  running_var_.trainable = false;
}

Var BatchNorm1d::Forward(Tape& tape, const Var& x, bool training) {
  SPIRL_CHECK(x.rows() == features(), gamma_.name + ": wrong feature count");
  Var gamma = tape.Param(&gamma_);
  Var beta = tape.Param(&beta_);
  const Eigen::Index n = x.cols();
  Vector mean, var;
  if (training) {
    SPIRL_CHECK(n >= 2, gamma_.name + ": training-mode batch norm needs at least 2 samples");
    mean = x.value().rowwise().mean();
    var = (x.value().colwise() - mean).array().square().rowwise().mean();
    const float unbias = static_cast<float>(n) / static_cast<float>(n - 1);
    running_mean_.value = (1.0f - momentum_) * running_mean_.value + momentum_ * mean;
    running_var_.value = (1.0f - momentum_) * running_var_.value + (momentum_ * unbias) * var;
  } else {
    mean = running_mean_.value.col(0);
    var = running_var_.value.col(0);
  }
  Vector inv_std = (var.array() + eps_).rsqrt();
  Matrix xhat = (x.value().colwise() - mean).array().colwise() * inv_std.array();
  Matrix y = (xhat.array().colwise() * gamma.value().col(0).array()).colwise() +
             beta.value().col(0).array();
  return tape.Record(std::move(y), {x, gamma, beta},
                     [x, gamma, beta, training, xhat = std::move(xhat),
                      inv_std = std::move(inv_std)](Tape& t, const Var& out) {
                       const Matrix& g = out.grad();
                       if (gamma.requires_grad())
                         t.AccumulateGrad(gamma, g.cwiseProduct(xhat).rowwise().sum());
                       if (beta.requires_grad()) t.AccumulateGrad(beta, g.rowwise().sum());
                       if (!x.requires_grad()) return;
                       Matrix dxhat = g.array().colwise() * gamma.value().col(0).array();
                       if (!training) {
                         t.AccumulateGrad(x, (dxhat.array().colwise() * inv_std.array()).matrix());
                         return;
                       }
                       // Batch statistics depend on x: dx = inv_std/N (N dxhat - sum dxhat - xhat
                       // sum(dxhat xhat)).
                       const float n_f = static_cast<float>(g.cols());
                       Vector sum_dxhat = dxhat.rowwise().sum();
                       Vector sum_dxhat_xhat = dxhat.cwiseProduct(xhat).rowwise().sum();
                       Matrix dx = (n_f * dxhat.array() - sum_dxhat.replicate(1, g.cols()).array() -
                                    xhat.array() * sum_dxhat_xhat.replicate(1, g.cols()).array())
                                       .colwise() *
                                   (inv_std.array() / n_f);
                       t.AccumulateGrad(x, dx);
                     });
}

void BatchNorm1d::CollectParameters(ParameterList* out) {
  out->push_back(&gamma_);
  out->push_back(&beta_);
}

void BatchNorm1d::CollectBuffers(ParameterList* out) {
  out->push_back(&running_mean_);
  out->push_back(&running_var_);
}

}  // namespace spirl::nn
