#pragma once
// SkillPriorNet: p(z | s) as in the SPiRL reference: Linear(in -> W) + LeakyReLU(0.2), then
// (layers - 1) x [Linear(W -> W, no bias) + BatchNorm + LeakyReLU(0.2)], then a linear head
// giving (mean, log-std) for the Gaussian prior or K components plus logits for the GMM.
// The SAC policy is a copy of this network (same class), initialised from its weights.

#include <memory>
#include <string>

#include "common/model/prior_distribution.h"
#include "common/nn/mlp.h"
#include "proto/skill_model.pb.h"

namespace spirl::model {

// State-conditioned distribution over skills; input is the selected prior features.
class SkillPriorNet : public nn::Module {
 public:
  SkillPriorNet(const std::string& name, const proto::SkillModelConfig& config, int input_dim,
                nn::Rng* rng);

  // s: input_dim x batch. training selects BatchNorm's mode (batch statistics + running
  // update) versus frozen running statistics.
  PriorDistribution Forward(nn::Tape& tape, const nn::Var& s, bool training);
  // The network's raw output (output_dim x batch) and the distribution it parameterises:
  // Forward(s) == Distribution(Output(s)). A frozen prior's outputs can be computed once and
  // kept (model::PriorOutputCache).
  nn::Var Output(nn::Tape& tape, const nn::Var& s, bool training);
  PriorDistribution Distribution(const nn::Var& output) const;

  void CollectParameters(nn::ParameterList* out) override { mlp_.CollectParameters(out); }
  void CollectBuffers(nn::ParameterList* out) override { mlp_.CollectBuffers(out); }

  int input_dim() const { return mlp_.spec().input; }
  int latent_dim() const { return latent_dim_; }
  int output_dim() const { return mlp_.spec().output; }
  // Adds `delta` to the head's log-std outputs (every component's): each Gaussian's std is
  // then scaled by exp(delta), its means and a mixture's weights unchanged (up to the
  // log-std bounds, which still clamp). How a policy starts as a sharpened copy of its prior
  // (agent.policy_init_temperature).
  void ShiftLogStd(float delta);
  // A Gaussian-mixture head (config prior GMM) rather than one Gaussian.
  bool is_mixture() const { return config_.prior() == proto::SkillModelConfig::GMM; }

 private:
  static nn::MlpSpec Spec(const proto::SkillModelConfig& config, int input_dim);
  proto::SkillModelConfig config_;
  int latent_dim_;
  nn::Mlp mlp_;
};

}  // namespace spirl::model
