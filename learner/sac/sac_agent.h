#pragma once
// SacAgent: prior-regularised SAC (SPiRL) and its baselines as one learner.
//   skill methods: pi(u|s) Gaussian, executed z = c tanh(u); D(s) = KL(pi(.|s) || p(.|s))
//     estimated from kl_samples reparameterised draws of u (or in closed form: kl_estimate
//     KL_ANALYTIC), clamped (p = learned prior for SPIRL, N(0, I) for SSP_NO_PRIOR);
//     SSP_ENTROPY: D(s) = log pi(z|s), the density of z, as SAC's entropy bonus.
//   flat methods: pi(u|s) over actions, a = tanh(u). FLAT_SAC and BC_SAC (policy initialised
//     from the behaviour-cloned p(a|s)): D(s) = log pi(a|s), minus the entropy. FLAT_PRIOR:
//     D(s) = KL(pi || p(a|s)) in u-space, estimated as for skills.
// Update (one batch): alpha <- towards target divergence; policy: E[-min Q(s, a~pi) +
// alpha D(s)]; critics: 0.5 MSE to y = R + gamma (1 - done)(min Qbar(s', a') - alpha D(s'))
// (agent.num_critics above 2: REDQ's ensemble, min over two target critics drawn per update,
// the policy on agent.policy_critic_pessimism's combination of all of them)
// (gamma^k instead of gamma where the batch carries a k-step discount: n-step targets);
// then Polyak targets; with clip_q_target, y is clamped to the Q bounds (SetQBounds); alpha
// stays at or below alpha_max where set. The update does not care where its batch came from.
// With SetThreads(2) the critics' halves of the update (the target critics' forward passes,
// the critics' fits; odd-numbered critics on the side thread) run on two threads: the same
// numbers, bit for bit.
// Not thread-safe (the side thread is internal).

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "common/io/counters.h"
#include "common/io/tensor_io.h"
#include "common/model/policy_net.h"
#include "common/model/prior_output_cache.h"
#include "common/model/skill_model.h"
#include "common/nn/mlp.h"
#include "common/obs/obs_spec.h"
#include "common/optim/adam.h"
#include "common/sync/side_thread.h"
#include "learner/sac/q_bounds.h"
#include "proto/sac.pb.h"
#include "replay/table/transition_ring.h"

namespace spirl::learner {

// Scalars of one update, for logs and metrics: means over the batch, and the health
// signals (Q's range over every critic, the largest target, D's spread over the batch, and
// the share of the batch's (state, dimension) entries where a Gaussian KL target's std is
// below kSharpPriorStd).
struct SacMetrics {
  double critic_loss = 0, q = 0, target_q = 0, policy_loss = 0, divergence = 0, alpha = 0;
  double q_min = 0, q_max = 0, target_q_max = 0, divergence_std = 0;
  double prior_sharp_fraction = 0;
};

// A prior std below which a KL to it is steep: moving the policy's mean by 0.01 there costs
// a KL of at least 0.5 (the flat prior's vertical move on block stacking's task states).
inline constexpr double kSharpPriorStd = 0.01;

// The learner's networks, optimisers and update rule.
class SacAgent {
 public:
  // `config` must be resolved (config::ResolveSacAgentConfig). Skill methods need `skill_model`
  // (its prior is the KL target and the policy's initialisation; it is not modified);
  // FLAT_PRIOR and BC_SAC need `flat_prior` (the same roles in action space).
  static StatusOr<std::unique_ptr<SacAgent>> Create(
      const proto::SacAgentConfig& config, const ObsSpec& obs_spec, int env_action_dim,
      model::SkillModel* skill_model, uint64_t seed, model::SkillPriorNet* flat_prior = nullptr,
      const proto::SkillModelConfig* flat_prior_config = nullptr);

  // The action to execute for one full observation: the skill z (skill methods) or the
  // environment action (flat); deterministic = the policy mean, squashed.
  nn::Vector Act(std::span<const float> obs, nn::Rng* rng, bool deterministic);
  // One gradient update on a batch of full observations. Without `update_policy` only the
  // critics (and their targets) are updated: the policy and alpha stay as they are
  // (agent.policy_update_delay's first updates; see PolicyUpdates).
  SacMetrics Update(const replay::TransitionBatch& batch, nn::Rng* rng, bool update_policy = true);
  // Whether update number `update` (0-based) of a run also updates the policy:
  // update >= agent.policy_update_delay.
  bool PolicyUpdates(int64_t update) const {
    return update >= static_cast<int64_t>(config_.policy_update_delay());
  }

  // A Gaussian-mixture prior (SPIRL or FLAT_PRIOR with a GMM prior) is not copied into the
  // Gaussian policy: the warm-up acts with ActWithPrior instead, and FitPolicyToPriorMode runs
  // once before the first update.
  bool HasMixturePrior() const;
  // scale * tanh(u), u sampled from the prior for one full observation; requires a prior.
  nn::Vector ActWithPrior(std::span<const float> obs, nn::Rng* rng);
  // Steps of FitPolicyToPriorMode: agent.mixture_prior_fit_steps, default 2000 with a mixture
  // prior, 0 without one.
  int MixturePriorFitSteps() const;
  // Fits the policy's mean and log std to the prior's heaviest component (its mode, as
  // `spirl evaluate --prior` acts) on batches of batch_size random columns of `obs` (full
  // observations), MixturePriorFitSteps() Adam steps at lr 1e-3 with their own moments.
  // Returns the mean squared error of the last batch (mean and log std together).
  double FitPolicyToPriorMode(const nn::Matrix& obs, nn::Rng* rng);

  // The range of Q the task's rewards allow (learner/sac/q_bounds.h): what clip_q_target
  // clamps the targets to and OutOfBounds checks. Unbounded until set.
  // The task's Q bounds in reward units; kept scaled by reward_scale, as Q is.
  void SetQBounds(const QBounds& bounds);
  // The critics' units: Q / reward_scale() is in the task's reward units (and so is alpha /
  // reward_scale() against D).
  double reward_scale() const { return config_.has_reward_scale() ? config_.reward_scale() : 1.0; }
  const QBounds& q_bounds() const { return q_bounds_; }
  // Whether the method pays a divergence cost (the KL methods), so that the bounds clip its
  // targets; the entropy methods' soft value holds an entropy bonus, unbounded below.
  bool HasDivergenceCost() const;
  // The lowest soft value the bounds allow at the current alpha: low - alpha kl_clamp / (1 -
  // gamma).
  double SoftQLow() const;
  // The highest soft value the bounds allow: high for the KL methods; for the entropy methods
  // high + alpha x the action box's largest entropy (dim log(2 scale), the uniform policy's) /
  // (1 - gamma), at the largest alpha of the run so far (at least the initial one).
  double SoftQHigh() const;
  // Did one update's Q range leave the bounds by more than their margin (always false without
  // bounds)? Entropy methods are checked above only: their soft Q has no lower bound.
  bool OutOfBounds(const SacMetrics& m) const;

  // 1 (default) or 2 threads for Update(); errors outside [1, 2]. Results do not depend on it.
  Status SetThreads(int threads);
  int threads() const { return side_thread_ != nullptr ? 2 : 1; }

  // Executed-action size (nz for skills, the env's action size for flat SAC).
  int action_dim() const { return action_dim_; }
  // The divergence the temperature is tuned towards (config's target_divergence, or the
  // method's default).
  float target_divergence() const { return target_divergence_; }
  double alpha() const;
  const proto::SacAgentConfig& config() const { return config_; }
  // Everything an exact resume needs: networks, targets, alpha, optimiser moments, with
  // CheckpointCounters (the optimisers' step counts, "optimizer/<which>/<param>/step").
  std::vector<io::NamedTensor> CheckpointTensors();
  std::vector<io::NamedCounter> CheckpointCounters();
  // Checkpoint state that older checkpoints lack, so it is stored beside CheckpointTensors
  // under its own name and optional on load: the largest alpha so far (the entropy methods'
  // upper Q bound, SoftQHigh, grows with it), as a 1 x 1 tensor. RestoreAlphaPeak takes the
  // stored tensor, or null for a checkpoint without one (then the current alpha).
  static constexpr const char* kAlphaPeakTensor = "alpha/peak";
  nn::Matrix AlphaPeakTensor() const;
  void RestoreAlphaPeak(const nn::Matrix* stored);
  double alpha_peak() const { return alpha_peak_; }
  // Parameters of the policy (what actors need) and of the critics.
  nn::ParameterList PolicyParameters() { return policy_->Parameters(); }
  // The policy network itself (snapshots publish its State()).
  model::PolicyNet& policy() { return *policy_; }
  nn::ParameterList CriticParameters();

  // Pieces of the update, exposed for tests (inputs are features x batch).
  nn::Matrix PolicyInput(const nn::Matrix& obs) const;
  nn::Matrix CriticInput(const nn::Matrix& obs) const;
  nn::Matrix CriticTarget(const replay::TransitionBatch& batch, nn::Rng* rng);
  // The same with the target critics' pair given instead of drawn (the policy's sample of a'
  // then comes first from `rng`).
  nn::Matrix CriticTarget(const replay::TransitionBatch& batch, nn::Rng* rng,
                          std::pair<int, int> pair);
  // D(s) per column for the given full observations (no gradient).
  nn::Matrix Divergence(const nn::Matrix& obs, nn::Rng* rng);
  // Every critic's Q(s, a) for full observations and executed actions (action_dim x B), no
  // gradient: num_critics() x B, row i = critic i.
  nn::Matrix CriticValues(const nn::Matrix& obs, const nn::Matrix& action);
  // agent.num_critics, 2 when unset.
  int num_critics() const { return static_cast<int>(critics_.size()); }
  // The two target critics whose min is an update's target: {0, 1} for two critics (no draw
  // from `rng`), else two distinct ones drawn uniformly (REDQ's subset of two).
  std::pair<int, int> DrawTargetPair(nn::Rng* rng) const;
  // The critics' action input for actions (action_dim x B) taken in full observations `obs`
  // (one column per action, or per column of each block of a mixture policy's K blocks of
  // the batch, B = K obs.cols()): the actions themselves, with critic_decoded_actions stacked over
  // the H actions the frozen decoder makes of them (+ H env_action_dim rows), and with
  // critic_prior_log_prob over the frozen prior's log p(a | s), clamped to +-kl_clamp and
  // divided by action_dim (+ 1 row), on `tape` (the gradient flows through both).
  nn::Var CriticAction(nn::Tape& tape, const nn::Matrix& obs, const nn::Var& action) const;
  nn::Matrix CriticAction(const nn::Matrix& obs, const nn::Matrix& action) const;
  // sum_k weights[k, j] values[0, k B + j] per state j (1 x B) for weights K x B and values
  // 1 x (K B): a mixture policy's expectation over its components.
  static nn::Var WeightedOverComponents(const nn::Var& weights, const nn::Var& values);
  // The prior-output cache of the KL target (null for methods without a prior KL).
  const model::PriorOutputCache* prior_cache() const { return prior_cache_.get(); }

 private:
  SacAgent(proto::SacAgentConfig config, int action_dim)
      : config_(std::move(config)), action_dim_(action_dim) {}
  struct PolicyOutput {
    nn::Var divergence;  // 1 x B
    // Executed actions: action_dim x B, or with a mixture policy action_dim x (K B), column
    // k B + j the sample of component k for state j.
    nn::Var action;
    // Mixture policy only: the component weights (K x B) and each sample's own clamped
    // log pi(u) - log p(u) (1 x K B, as `action`); divergence = their weighted sum per state.
    nn::Var weights, component_divergence;
    double prior_sharp_fraction = 0;  // SacMetrics::prior_sharp_fraction (Gaussian priors)

    // Samples per state in `action`: K for a mixture policy, else 1.
    int SamplesPerState() const { return weights.valid() ? weights.rows() : 1; }
    // D of each sample in `action`: 1 x (SamplesPerState() B).
    const nn::Var& SampleDivergence() const {
      return weights.valid() ? component_divergence : divergence;
    }
    // A per-sample quantity (1 x (SamplesPerState() B)) as its expectation per state (1 x B):
    // the weighted sum over a mixture's components, else itself.
    nn::Var PerState(const nn::Var& per_sample) const {
      return weights.valid() ? WeightedOverComponents(weights, per_sample) : per_sample;
    }
    // The same for values without a gradient.
    nn::Matrix PerState(nn::Matrix per_sample) const {
      if (!weights.valid()) return per_sample;
      nn::Tape t;
      return WeightedOverComponents(t.Constant(weights.value()), t.Constant(std::move(per_sample)))
          .value();
    }
  };
  // Samples u ~ pi(s) (reparameterised) and computes D(s) on `tape`.
  PolicyOutput EvaluatePolicy(nn::Tape& tape, const nn::Matrix& obs, nn::Rng* rng);
  // EvaluatePolicy for a mixture policy: one reparameterised sample per component.
  PolicyOutput EvaluateMixturePolicy(nn::Tape& tape, const nn::Matrix& obs, nn::Rng* rng);
  // The critics' target for `b` given the policy's output on b.next_obs, from the min of the
  // target critics `pair` (DrawTargetPair).
  nn::Matrix CriticTargetFrom(const replay::TransitionBatch& b, const PolicyOutput& next,
                              std::pair<int, int> pair);
  // Runs f(i) for every critic i: the odd ones on the side thread with SetThreads(2), each
  // half in descending order (f(1) and f(0) for two critics, as RunPair).
  void ForEachCritic(const std::function<void(int)>& f);
  nn::Var Q(nn::Tape& tape, nn::Mlp& critic, const nn::Var& critic_in, const nn::Var& action);
  // The Q the policy maximises at (s, a), CombineCritics of the critics (for two, min(Q0, Q1)
  // unless agent.policy_critic_pessimism is set), as one node on `tape`, the critics' own
  // passes on `critic_tapes` (one per critic, num_critics() of them); for two critics at
  // pessimism 1 the same values and action gradient as nn::Min of the two on `tape`. The
  // critic tapes must outlive tape.Backward.
  nn::Var PolicyQ(nn::Tape& tape, std::vector<nn::Tape>& critic_tapes, const nn::Matrix& critic_in,
                  const nn::Var& action);
  float PolicyCriticPessimism() const;  // agent.policy_critic_pessimism, 1 when unset
  // Executed action = scale * tanh(u): the skill scale, or 1 for environment actions.
  float ActionScale() const;

  proto::SacAgentConfig config_;
  int action_dim_;
  float target_divergence_ = 0;
  QBounds q_bounds_;
  double alpha_peak_ = 0;  // the largest alpha after any update (SoftQHigh; kAlphaPeakTensor)
  ObsSelector critic_select_;
  model::SkillDecoder* critic_decoder_ = nullptr;  // critic_decoded_actions' (frozen), or null
  int critic_dim_ = 0;
  std::unique_ptr<model::PolicyNet> policy_;
  model::SkillPriorNet* prior_ = nullptr;  // frozen KL target / initialisation, owned by the caller
  std::unique_ptr<model::PriorOutputCache> prior_cache_;  // prior_'s outputs, for the KL
  std::vector<std::unique_ptr<nn::Mlp>> critics_, targets_;
  nn::Parameter log_alpha_{"alpha/log_alpha", 1, 1};
  std::unique_ptr<optim::Adam> policy_optimizer_, critic_optimizer_, alpha_optimizer_;
  std::unique_ptr<SideThread> side_thread_;  // set by SetThreads(2)
};

// For progress lines: "  prior cache 93% hits" (over the run so far), or "" without a cache.
std::string PriorCacheLogSuffix(const SacAgent& agent);

}  // namespace spirl::learner
