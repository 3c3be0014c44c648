#pragma once
// PolicyNet: the high-level SAC policy pi(u | s), the one network the learner trains and the
// actors run. Skill methods and the flat-prior methods use the prior's architecture
// (SkillPriorNet with a Gaussian head, or the prior's mixture head with mixture_policy) over
// the prior's inputs plus optional extra parts;
// FLAT_SAC uses a plain MLP. The executed action is scale * tanh(u) (scale = skill_scale for
// skills, 1 for environment actions), or, for a KL skill method, scale * tanh(u / scale)
// (SKILL_SQUASH_SCALED_TANH) or c + h tanh((u - c) / h) per dimension (SKILL_SQUASH_BOX).
// Snapshots carry State() by name, so an actor rebuilds
// the same PolicyNet from the config and the pretrained spec and loads a snapshot into it.
// Not thread-safe.

#include <memory>
#include <span>

#include "common/model/skill_prior_net.h"
#include "common/nn/distributions/diag_gaussian.h"
#include "common/nn/mlp.h"
#include "common/nn/random.h"
#include "common/obs/obs_spec.h"
#include "common/status.h"
#include "proto/sac.pb.h"

namespace spirl::model {

class PolicyNet {
 public:
  // `config` must be resolved (config::ResolveSacAgentConfig). `prior_config` is the
  // pretrained prior's model config (the skill model's, or the flat prior's), required for
  // every method but FLAT_SAC. Errors: InvalidArgument when an observation part is unknown or
  // the prior's input / output sizes do not match `spec` and `action_dim`.
  static StatusOr<std::unique_ptr<PolicyNet>> Create(const proto::SacAgentConfig& config,
                                                     const ObsSpec& spec, int action_dim,
                                                     const proto::SkillModelConfig* prior_config,
                                                     nn::Rng* init);

  // Policy input (prior features, then extra parts) of full observations (obs_dim x B).
  nn::Matrix Input(const nn::Matrix& obs) const;
  // Prior input features of full observations (what the frozen prior sees).
  nn::Matrix PriorInput(const nn::Matrix& obs) const;
  // pi(u | s) on `tape` for full observations; not for a mixture policy.
  nn::DiagGaussian Forward(nn::Tape& tape, const nn::Matrix& obs);
  // pi(u | s) as a distribution: the mixture (agent.mixture_policy) or the Gaussian. With a
  // spread source (UseSpreadOf) a mixture's log-stds are the source's at the same states;
  // `spread_output` may carry the source's raw outputs for `obs` (SkillPriorNet::Output, e.g.
  // from a PriorOutputCache), or the source is run here.
  PriorDistribution ForwardDistribution(nn::Tape& tape, const nn::Matrix& obs,
                                        const nn::Matrix* spread_output = nullptr);
  // agent.policy_spread_from_prior: a mixture policy whose components' log-stds are not its
  // own but `prior`'s (frozen, the same components) plus `log_shift` at every state, so RL
  // moves only its means and weights. `prior` must outlive the policy.
  void UseSpreadOf(SkillPriorNet* prior, float log_shift);
  // A Gaussian-mixture policy, a copy of a mixture prior (agent.mixture_policy). Act's
  // deterministic action is then its heaviest component's mean, as the prior's mode.
  bool is_mixture() const { return mixture_; }
  // Executed actions (action_dim x B) for full observations: Execute(u), u ~ pi or its mean
  // when `deterministic`. A `temperature` other than 1 scales a sample's spread about its
  // mean (PriorDistribution::SampleAtTemperature): the evaluation's sharpened policy.
  nn::Matrix Act(const nn::Matrix& obs, nn::Rng* rng, bool deterministic, float temperature = 1.0f);
  nn::Vector Act(std::span<const float> obs, nn::Rng* rng, bool deterministic,
                 float temperature = 1.0f);
  // The executed action of one full observation with `prior` in the policy's place:
  // Execute(u), u sampled from prior(PriorInput(obs)) or its mode when `deterministic`; a null
  // prior is N(0, I) (mode 0). What the prior-initialised policy does before any update.
  // `temperature` as for Act.
  nn::Vector ActWithPrior(SkillPriorNet* prior, std::span<const float> obs, nn::Rng* rng,
                          bool deterministic, float temperature = 1.0f) const;

  // The executed action of pre-squash values u (action_dim x B): scale * tanh(u),
  // scale * tanh(u / scale) (SKILL_SQUASH_SCALED_TANH), or SquashBox (SKILL_SQUASH_BOX).
  nn::Var Execute(const nn::Var& u) const;
  nn::Matrix Execute(const nn::Matrix& u) const;
  // scale * tanh(inner_scale * u): Execute's map with inner_scale 1 (SKILL_SQUASH_TANH) or
  // 1 / scale (SKILL_SQUASH_SCALED_TANH), for callers without a PolicyNet.
  static nn::Matrix Squash(const nn::Matrix& u, float scale, float inner_scale);
  // SKILL_SQUASH_BOX's map, row d of u into (low[d], high[d]): c + h tanh((u - c) / h), c and
  // h the interval's centre and half-width (slope 1 at c). `low` and `high` have u's rows.
  static nn::Matrix SquashBox(const nn::Matrix& u, const nn::Vector& low, const nn::Vector& high);

  int action_dim() const { return action_dim_; }
  float action_scale() const { return action_scale_; }
  int prior_dim() const { return prior_dim_; }
  // The SkillPriorNet-shaped policy, or nullptr for FLAT_SAC's MLP.
  SkillPriorNet* prior_shaped() { return skill_policy_; }
  nn::Module& module() { return *module_; }
  nn::ParameterList Parameters() { return module_->Parameters(); }
  // Parameters and buffers: what snapshots and checkpoints carry.
  nn::ParameterList State() { return module_->State(); }

 private:
  PolicyNet() = default;

  int action_dim_ = 0;
  bool mixture_ = false;
  float action_scale_ = 1.0f;
  float inner_scale_ = 1.0f;  // u's factor inside the tanh: 1, or 1 / scale
  // SKILL_SQUASH_BOX's box (empty otherwise): per latent dimension, its centre and half-width.
  nn::Vector box_centre_, box_half_;
  // c + h tanh((u - c) / h), row by row.
  static nn::Matrix SquashAbout(const nn::Matrix& u, const nn::Vector& c, const nn::Vector& h);
  ObsSelector prior_select_, extra_select_;
  int prior_dim_ = 0, extra_dim_ = 0;
  std::unique_ptr<nn::Module> module_;
  SkillPriorNet* skill_policy_ = nullptr;
  nn::Mlp* flat_policy_ = nullptr;
  SkillPriorNet* spread_source_ = nullptr;  // UseSpreadOf's prior, or null
  float spread_log_shift_ = 0.0f;
};

}  // namespace spirl::model
