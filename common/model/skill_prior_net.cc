#include "common/model/skill_prior_net.h"

#include "common/nn/init.h"
#include "common/status.h"

namespace spirl::model {

nn::MlpSpec SkillPriorNet::Spec(const proto::SkillModelConfig& c, int input_dim) {
  const int nz = static_cast<int>(c.latent_dim());
  const int out = c.prior() == proto::SkillModelConfig::GMM
                      ? nn::GaussianMixture::OutputRows(static_cast<int>(c.gmm_components()), nz)
                      : 2 * nz;
  return nn::MlpSpec{.input = input_dim,
                     .hidden = std::vector<int>(c.prior_layers(), static_cast<int>(c.hidden())),
                     .output = out,
                     .activation = nn::Activation::kLeakyRelu,
                     .leaky_slope = 0.2f,
                     .batch_norm_from = 1};
}

SkillPriorNet::SkillPriorNet(const std::string& name, const proto::SkillModelConfig& config,
                             int input_dim, nn::Rng* rng)
    : config_(config),
      latent_dim_(static_cast<int>(config.latent_dim())),
      mlp_(name, Spec(config, input_dim), rng) {}

PriorDistribution SkillPriorNet::Forward(nn::Tape& tape, const nn::Var& s, bool training) {
  return Distribution(Output(tape, s, training));
}

nn::Var SkillPriorNet::Output(nn::Tape& tape, const nn::Var& s, bool training) {
  return mlp_.Forward(tape, s, training);
}

void SkillPriorNet::ShiftLogStd(float delta) {
  nn::Linear& head = mlp_.layer(mlp_.num_layers() - 1);
  SPIRL_CHECK(head.has_bias(), "SkillPriorNet::ShiftLogStd: the head has no bias");
  nn::Matrix& bias = head.bias().value;
  const int components = is_mixture() ? static_cast<int>(config_.gmm_components()) : 1;
  // Component k's rows: [2 k L, (2 k + 1) L) mean, then L of log-std.
  for (int k = 0; k < components; ++k)
    bias.middleRows((2 * k + 1) * latent_dim_, latent_dim_).array() += delta;
}

PriorDistribution SkillPriorNet::Distribution(const nn::Var& out) const {
  const nn::LogStdBounds bounds{config_.log_std_min(), config_.log_std_max()};
  if (config_.prior() == proto::SkillModelConfig::GMM) {
    return PriorDistribution(nn::GaussianMixture::FromNetworkOutput(
        out, static_cast<int>(config_.gmm_components()), latent_dim_, bounds));
  }
  return PriorDistribution(nn::DiagGaussian::FromMeanLogStd(out, bounds));
}

}  // namespace spirl::model
