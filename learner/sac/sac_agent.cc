#include "learner/sac/sac_agent.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "common/config/train_config.h"
#include "common/nn/distributions/sampled_kl.h"
#include "common/nn/distributions/tanh_gaussian.h"
#include "common/nn/parameter_io.h"
#include "common/optim/polyak.h"
#include "learner/sac/critic_pessimism.h"

namespace spirl::learner {
namespace {

constexpr int kDefaultPriorCacheEntries = 1 << 18;

std::vector<std::string> Names(const google::protobuf::RepeatedPtrField<std::string>& names) {
  return {names.begin(), names.end()};
}

nn::Matrix Select(const ObsSelector& selector, const nn::Matrix& obs) {
  nn::Matrix out(selector.dim(), obs.cols());
  for (Eigen::Index i = 0; i < obs.cols(); ++i) {
    selector.Apply(std::span<const float>(obs.col(i).data(), obs.rows()),
                   std::span<float>(out.col(i).data(), selector.dim()));
  }
  return out;
}

// `m`'s columns side by side `times` times (a mixture policy's K blocks of the batch); `m`
// itself, moved, for once.
nn::Matrix RepeatColumns(nn::Matrix m, int times) {
  if (times == 1) return m;
  return m.replicate(1, times);
}

nn::MlpSpec CriticSpec(int input, const proto::SacAgentConfig& c) {
  return nn::MlpSpec{.input = input,
                     .hidden = {c.critic_hidden().begin(), c.critic_hidden().end()},
                     .output = 1,
                     .activation = nn::Activation::kLeakyRelu,
                     .leaky_slope = 0.2f};
}

// Copies the prior's weights into the policy; the policy's first layer may have extra input
// columns (zeroed, so the initial policy equals the prior) and a GMM prior's head is skipped.
void InitialisePolicyFromPrior(model::SkillPriorNet* prior, model::SkillPriorNet* policy) {
  nn::ParameterList from = prior->State(), to = policy->State();
  SPIRL_CHECK(from.size() == to.size(), "policy and prior architectures differ");
  for (size_t i = 0; i < from.size(); ++i) {
    const nn::Matrix& src = from[i]->value;
    nn::Matrix& dst = to[i]->value;
    if (src.rows() == dst.rows() && src.cols() == dst.cols()) {
      dst = src;
    } else if (i == 0 && src.rows() == dst.rows() && src.cols() < dst.cols()) {
      dst.leftCols(src.cols()) = src;
      dst.rightCols(dst.cols() - src.cols()).setZero();
    }  // else: a GMM head does not fit a Gaussian policy; keep its fresh initialisation.
  }
}

}  // namespace

StatusOr<std::unique_ptr<SacAgent>> SacAgent::Create(
    const proto::SacAgentConfig& config, const ObsSpec& spec, int env_action_dim,
    model::SkillModel* skill_model, uint64_t seed, model::SkillPriorNet* flat_prior,
    const proto::SkillModelConfig* flat_prior_config) {
  const proto::SacMethod method = config.method();
  const bool skills = config::IsSkillMethod(method);
  if (skills && skill_model == nullptr)
    return InvalidArgumentError("skill-space SAC needs a pretrained skill model");
  if (config::UsesFlatPrior(method) && (flat_prior == nullptr || flat_prior_config == nullptr)) {
    return InvalidArgumentError(proto::SacMethod_Name(method) +
                                " needs a flat prior (`spirl pretrain --flat`)");
  }
  const int action_dim =
      skills ? static_cast<int>(skill_model->config().latent_dim()) : env_action_dim;
  auto agent = std::unique_ptr<SacAgent>(new SacAgent(config, action_dim));
  nn::Rng rng = nn::Rng(seed).Fork("agent_init");

  SPIRL_ASSIGN_OR_RETURN(agent->critic_select_,
                         ObsSelector::Create(spec, Names(config.critic_obs_parts())));
  agent->critic_dim_ = agent->critic_select_.dim();
  const proto::SkillModelConfig* prior_config = nullptr;
  if (config::HasPriorShapedPolicy(method)) {
    // The policy copies the architecture (and, except for SSP, the weights) of the prior it
    // is regularised towards or initialised from: the skill prior, or the flat p(a|s).
    prior_config = skills ? &skill_model->config() : flat_prior_config;
    agent->prior_ = skills ? &skill_model->prior() : flat_prior;
  }
  SPIRL_ASSIGN_OR_RETURN(agent->policy_,
                         model::PolicyNet::Create(config, spec, action_dim, prior_config, &rng));
  if (config.clip_q_target() && config::IsEntropyMethod(method)) {
    // CriticTargetFrom clips only where the soft Q has bounds: with an entropy bonus,
    // -alpha log pi is unbounded below (a sharp policy), so no range follows from the rewards.
    return InvalidArgumentError(
        "clip_q_target applies to the KL methods (" + config::MethodNames(config::IsKlMethod) +
        "), not to " + proto::SacMethod_Name(method) +
        ": an entropy bonus leaves the soft Q without a lower bound, so its targets would not be "
        "clipped; remove the field");
  }
  if (config.kl_estimate() == proto::KL_ANALYTIC) {
    if (config::IsEntropyMethod(method)) {
      return InvalidArgumentError("kl_estimate: KL_ANALYTIC applies to the KL methods (" +
                                  config::MethodNames(config::IsKlMethod) + "), not to " +
                                  proto::SacMethod_Name(method));
    }
    if (method != proto::SSP_NO_PRIOR && prior_config->prior() == proto::SkillModelConfig::GMM) {
      return InvalidArgumentError(
          "kl_estimate: KL_ANALYTIC needs a Gaussian prior, but the pretrained prior is a "
          "Gaussian mixture (GMM), whose KL has no closed form; use KL_SAMPLED");
    }
  }
  if (agent->prior_ != nullptr) {
    if (agent->policy_->prior_dim() != agent->prior_->input_dim()) {
      return InvalidArgumentError(
          "environment prior input has " + std::to_string(agent->policy_->prior_dim()) +
          " dims, the pretrained prior expects " + std::to_string(agent->prior_->input_dim()));
    }
    agent->prior_->SetTrainable(false);
    if (method == proto::SPIRL || method == proto::FLAT_PRIOR) {
      const int entries = config.has_prior_cache_entries()
                              ? static_cast<int>(config.prior_cache_entries())
                              : kDefaultPriorCacheEntries;
      agent->prior_cache_ = std::make_unique<model::PriorOutputCache>(agent->prior_, entries);
    }
    if (!config::IsSkillMethodWithoutPrior(method)) {
      InitialisePolicyFromPrior(agent->prior_, agent->policy_->prior_shaped());
      // A Gaussian policy of a mixture prior gets its std from FitPolicyToPriorMode instead.
      if (config.has_policy_init_temperature() &&
          (agent->policy_->is_mixture() || !agent->prior_->is_mixture()))
        agent->policy_->prior_shaped()->ShiftLogStd(config::PolicyInitLogStdShift(config));
      if (config.policy_spread_from_prior())
        agent->policy_->UseSpreadOf(agent->prior_, config::PolicyInitLogStdShift(config));
    }
  }
  // Entropy methods: D = log pi(a|s) = -entropy, so SAC's target entropy -dim(A) is a target
  // D of +dim(A). In skill space the reference's log-density of z = s tanh(u) counts log s once,
  // not once per dimension (clvrai/spirl rl/components/policy.py, _tanh_squash_output), so its
  // target entropy -dim(z) is our exact D = dim(z) - (dim(z) - 1) log s.
  const bool entropy = config::IsEntropyMethod(method);
  const float entropy_target =
      skills ? static_cast<float>(action_dim) -
                   static_cast<float>(action_dim - 1) * std::log(agent->policy_->action_scale())
             : static_cast<float>(action_dim);
  agent->target_divergence_ = config.has_target_divergence() ? config.target_divergence()
                              : entropy                      ? entropy_target
                                                             : 1.0f;
  int decoded_dim = 0;
  if (config.critic_decoded_actions()) {
    if (!skills) {
      return InvalidArgumentError("critic_decoded_actions applies to the skill methods (" +
                                  config::MethodNames(config::IsSkillMethod) + "), not to " +
                                  proto::SacMethod_Name(method));
    }
    if (skill_model->decoder().closed_loop()) {
      return InvalidArgumentError(
          "critic_decoded_actions needs an open-loop skill decoder: a closed-loop decoder's "
          "actions depend on the states the skill will meet, which the critic cannot know");
    }
    agent->critic_decoder_ = &skill_model->decoder();
    agent->critic_decoder_->SetTrainable(false);
    decoded_dim = static_cast<int>(skill_model->config().horizon()) * env_action_dim;
  }
  if (config.critic_prior_log_prob() && agent->prior_cache_ == nullptr) {
    return InvalidArgumentError(
        "critic_prior_log_prob reads the skill prior's log-density of the skill: it applies to "
        "SPIRL, not " +
        proto::SacMethod_Name(method));
  }
  const int prior_log_prob_dim = config.critic_prior_log_prob() ? 1 : 0;
  const int num_critics = config.has_num_critics() ? static_cast<int>(config.num_critics()) : 2;
  for (int i = 0; i < num_critics; ++i) {
    const int in = agent->critic_dim_ + action_dim + decoded_dim + prior_log_prob_dim;
    agent->critics_.push_back(
        std::make_unique<nn::Mlp>("critic" + std::to_string(i), CriticSpec(in, config), &rng));
    agent->targets_.push_back(
        std::make_unique<nn::Mlp>("target" + std::to_string(i), CriticSpec(in, config), &rng));
    nn::CopyValues(agent->critics_[i]->Parameters(), agent->targets_[i]->Parameters());
    agent->targets_[i]->SetTrainable(false);
  }
  agent->log_alpha_.value(0, 0) = std::log(config.initial_alpha());
  const optim::AdamOptions adam{.lr = config.learning_rate()};
  agent->policy_optimizer_ = std::make_unique<optim::Adam>(
      agent->policy_->Parameters(),
      optim::AdamOptions{.lr = config.has_policy_learning_rate() ? config.policy_learning_rate()
                                                                 : config.learning_rate()});
  agent->critic_optimizer_ = std::make_unique<optim::Adam>(agent->CriticParameters(), adam);
  agent->alpha_optimizer_ =
      std::make_unique<optim::Adam>(nn::ParameterList{&agent->log_alpha_}, adam);
  return agent;
}

Status SacAgent::SetThreads(int threads) {
  if (threads < 1 || threads > 2)
    return InvalidArgumentError("threads must be 1 or 2, got " + std::to_string(threads));
  if (threads == 1) side_thread_.reset();
  if (threads == 2 && side_thread_ == nullptr) side_thread_ = std::make_unique<SideThread>();
  return OkStatus();
}

float SacAgent::ActionScale() const { return policy_->action_scale(); }

double SacAgent::alpha() const { return std::exp(static_cast<double>(log_alpha_.value(0, 0))); }

nn::ParameterList SacAgent::CriticParameters() {
  nn::ParameterList params;
  for (auto& c : critics_) c->CollectParameters(&params);
  return params;
}

nn::Matrix SacAgent::PolicyInput(const nn::Matrix& obs) const { return policy_->Input(obs); }

nn::Matrix SacAgent::CriticInput(const nn::Matrix& obs) const {
  return Select(critic_select_, obs);
}

SacAgent::PolicyOutput SacAgent::EvaluatePolicy(nn::Tape& tape, const nn::Matrix& obs,
                                                nn::Rng* rng) {
  if (policy_->is_mixture()) return EvaluateMixturePolicy(tape, obs, rng);
  nn::DiagGaussian pi = policy_->Forward(tape, obs);
  const nn::KlClamp clamp{true, -config_.kl_clamp(), config_.kl_clamp()};
  PolicyOutput out;
  const proto::SacMethod method = config_.method();
  if (config::IsEntropyMethod(method)) {
    // Flat methods act in [-1, 1] (ActionScale() is 1); SSP_ENTROPY's skills are 2 tanh(u).
    nn::TanhGaussian squashed{pi, ActionScale()};
    nn::TanhSample sample = squashed.Sample(tape, rng);
    out.action = sample.z;
    out.divergence = squashed.LogProbFromPreTanh(sample.u);
    return out;
  }
  nn::Var u = pi.Sample(tape, rng);
  out.action = policy_->Execute(u);
  const bool analytic = config_.kl_estimate() == proto::KL_ANALYTIC;
  if (method == proto::SPIRL || method == proto::FLAT_PRIOR) {
    // The prior is frozen: its outputs come from the cache (the same bits as computing them).
    model::PriorDistribution prior =
        prior_->Distribution(tape.Constant(prior_cache_->Outputs(policy_->PriorInput(obs))));
    if (prior.is_gaussian()) {
      const nn::Matrix& log_std = prior.gaussian().log_std.value();
      out.prior_sharp_fraction =
          (log_std.array() < static_cast<float>(std::log(kSharpPriorStd))).cast<double>().mean();
    }
    if (analytic) {
      // Checked at Create: the prior is Gaussian.
      out.divergence = nn::Clamp(nn::KlDivergence(pi, prior.gaussian()), clamp.lo, clamp.hi);
    } else {
      out.divergence =
          nn::SampledKl(pi, nn::LogProbFn([&prior](const nn::Var& x) { return prior.LogProb(x); }),
                        static_cast<int>(config_.kl_samples()), rng, clamp);
    }
  } else if (analytic) {
    out.divergence = nn::Clamp(nn::KlToStandardNormal(pi), clamp.lo, clamp.hi);
  } else {
    nn::DiagGaussian unit = nn::DiagGaussian::StandardNormal(tape, pi.latent_dim(), pi.batch());
    out.divergence = nn::SampledKl(pi, unit, static_cast<int>(config_.kl_samples()), rng, clamp);
  }
  return out;
}

SacAgent::PolicyOutput SacAgent::EvaluateMixturePolicy(nn::Tape& tape, const nn::Matrix& obs,
                                                       nn::Rng* rng) {
  // E_pi[f] = sum_k w_k E_{u ~ N_k}[f(u)]: exact over the components (so the weights get
  // their gradient without a score function), one reparameterised draw within each.
  const nn::Matrix prior_out = prior_cache_->Outputs(policy_->PriorInput(obs));
  const model::PriorDistribution pi_dist = policy_->ForwardDistribution(tape, obs, &prior_out);
  const nn::GaussianMixture& pi = pi_dist.mixture();
  const model::PriorDistribution prior = prior_->Distribution(tape.Constant(prior_out));
  const int k_count = pi.num_components();
  std::vector<nn::Var> samples, divergences;
  for (int k = 0; k < k_count; ++k) {
    nn::Var u = pi.components[k].Sample(tape, rng);
    divergences.push_back(nn::Clamp(nn::Sub(pi.LogProb(u), prior.LogProb(u)), -config_.kl_clamp(),
                                    config_.kl_clamp()));
    samples.push_back(std::move(u));
  }
  PolicyOutput out;
  out.action = policy_->Execute(nn::ConcatCols(samples));
  out.weights = nn::Exp(pi.LogWeights());
  out.component_divergence = nn::ConcatCols(divergences);
  out.divergence = WeightedOverComponents(out.weights, out.component_divergence);
  return out;
}

nn::Var SacAgent::WeightedOverComponents(const nn::Var& weights, const nn::Var& values) {
  const int k_count = static_cast<int>(weights.rows()), batch = static_cast<int>(weights.cols());
  SPIRL_CHECK(values.rows() == 1 && values.cols() == k_count * batch,
              "WeightedOverComponents: values must be 1 x (K B)");
  nn::Var sum;
  for (int k = 0; k < k_count; ++k) {
    nn::Var term = nn::Mul(nn::SliceRows(weights, k, 1), nn::SliceCols(values, k * batch, batch));
    sum = k == 0 ? term : nn::Add(sum, term);
  }
  return sum;
}

nn::Var SacAgent::CriticAction(nn::Tape& tape, const nn::Matrix& obs, const nn::Var& action) const {
  if (critic_decoder_ == nullptr && !config_.critic_prior_log_prob()) return action;
  std::vector<nn::Var> parts = {action};
  if (critic_decoder_ != nullptr) {
    for (nn::Var& step : critic_decoder_->Decode(tape, action, {}))
      parts.push_back(std::move(step));
  }
  if (config_.critic_prior_log_prob()) {
    SPIRL_CHECK(obs.cols() > 0 && action.cols() % obs.cols() == 0,
                "CriticAction: the actions must be whole blocks of one per observation");
    const int blocks = static_cast<int>(action.cols() / obs.cols());
    const model::PriorDistribution prior = prior_->Distribution(
        tape.Constant(RepeatColumns(prior_cache_->Outputs(policy_->PriorInput(obs)), blocks)));
    parts.push_back(
        nn::Scale(nn::Clamp(prior.LogProb(action), -config_.kl_clamp(), config_.kl_clamp()),
                  1.0f / static_cast<float>(action_dim_)));
  }
  return nn::ConcatRows(parts);
}

nn::Matrix SacAgent::CriticAction(const nn::Matrix& obs, const nn::Matrix& action) const {
  if (critic_decoder_ == nullptr && !config_.critic_prior_log_prob()) return action;
  nn::Tape tape;
  return CriticAction(tape, obs, tape.Constant(action)).value();
}

nn::Var SacAgent::Q(nn::Tape& tape, nn::Mlp& critic, const nn::Var& critic_in,
                    const nn::Var& action) {
  return critic.Forward(tape, nn::ConcatRows({critic_in, action}), /*training=*/false);
}

float SacAgent::PolicyCriticPessimism() const {
  return config_.has_policy_critic_pessimism() ? config_.policy_critic_pessimism() : 1.0f;
}

void SacAgent::ForEachCritic(const std::function<void(int)>& f) {
  const int n = num_critics();
  auto half = [&](int parity) {
    for (int i = n - 1; i >= 0; --i)
      if (i % 2 == parity) f(i);
  };
  RunPair(
      side_thread_.get(), [&] { half(1); }, [&] { half(0); });
}

std::pair<int, int> SacAgent::DrawTargetPair(nn::Rng* rng) const {
  const int n = num_critics();
  if (n == 2) return {0, 1};
  const int first = rng->UniformInt(0, n - 1);
  int second = rng->UniformInt(0, n - 2);
  if (second >= first) ++second;
  return {first, second};
}

nn::Var SacAgent::PolicyQ(nn::Tape& tape, std::vector<nn::Tape>& critic_tapes,
                          const nn::Matrix& critic_in, const nn::Var& action) {
  const int n = num_critics();
  SPIRL_CHECK(static_cast<int>(critic_tapes.size()) == n, "PolicyQ: one tape per critic");
  std::vector<nn::Var> action_in(n), q(n);
  ForEachCritic([&](int i) {
    nn::Tape& t = critic_tapes[i];
    action_in[i] = t.Input(action.value());
    q[i] = Q(t, *critics_[i], t.Constant(critic_in), action_in[i]);
  });
  std::vector<nn::Matrix> values;
  values.reserve(n);
  for (const nn::Var& qi : q) values.push_back(qi.value());
  PessimisticQ combined = CombineCritics(values, PolicyCriticPessimism());
  return tape.Record(std::move(combined.value), {action},
                     [this, &critic_tapes, action, action_in, q,
                      weights = std::move(combined.weights)](nn::Tape& t, const nn::Var& out) {
                       ForEachCritic([&](int i) {
                         critic_tapes[i].Backward(q[i], out.grad().cwiseProduct(weights[i]));
                       });
                       // One tape would have added the last critic's part first, then the
                       // others' down to critic 0's.
                       nn::Matrix grad = action_in.back().grad();
                       for (int i = static_cast<int>(action_in.size()) - 2; i >= 0; --i)
                         grad += action_in[i].grad();
                       t.AccumulateGrad(action, std::move(grad));
                     });
}

nn::Vector SacAgent::Act(std::span<const float> obs, nn::Rng* rng, bool deterministic) {
  return policy_->Act(obs, rng, deterministic);
}

nn::Matrix SacAgent::Divergence(const nn::Matrix& obs, nn::Rng* rng) {
  nn::Tape tape;
  return EvaluatePolicy(tape, obs, rng).divergence.value();
}

nn::Matrix SacAgent::CriticValues(const nn::Matrix& obs, const nn::Matrix& action) {
  SPIRL_CHECK(action.rows() == action_dim_ && action.cols() == obs.cols(),
              "CriticValues: action must be action_dim x (observations)");
  const nn::Matrix critic_in = CriticInput(obs);
  const nn::Matrix action_in = CriticAction(obs, action);
  nn::Matrix q(num_critics(), obs.cols());
  for (int i = 0; i < num_critics(); ++i) {
    nn::Tape t;
    q.row(i) = Q(t, *critics_[i], t.Constant(critic_in), t.Constant(action_in)).value();
  }
  return q;
}

void SacAgent::SetQBounds(const QBounds& bounds) {
  q_bounds_ = bounds;
  const double scale = reward_scale();
  if (scale != 1.0) {
    q_bounds_.low *= scale;
    q_bounds_.high *= scale;
  }
}

nn::Matrix SacAgent::CriticTarget(const replay::TransitionBatch& b, nn::Rng* rng) {
  const std::pair<int, int> pair = DrawTargetPair(rng);  // before a', as Update draws it
  return CriticTarget(b, rng, pair);
}

nn::Matrix SacAgent::CriticTarget(const replay::TransitionBatch& b, nn::Rng* rng,
                                  std::pair<int, int> pair) {
  SPIRL_CHECK(pair.first != pair.second && pair.first >= 0 && pair.second >= 0 &&
                  pair.first < num_critics() && pair.second < num_critics(),
              "CriticTarget: the pair must be two different critics");
  nn::Tape tape;
  return CriticTargetFrom(b, EvaluatePolicy(tape, b.next_obs, rng), pair);
}

nn::Matrix SacAgent::CriticTargetFrom(const replay::TransitionBatch& b, const PolicyOutput& next,
                                      std::pair<int, int> pair) {
  // A mixture policy's actions are K blocks of the batch: the states repeat for each block.
  const nn::Matrix next_action = CriticAction(b.next_obs, next.action.value());
  const nn::Matrix critic_in = RepeatColumns(CriticInput(b.next_obs), next.SamplesPerState());
  // The two target critics are independent: one per thread with SetThreads(2).
  nn::Matrix target_q[2];
  auto evaluate = [&](int slot, int i) {
    nn::Tape t;
    target_q[slot] = Q(t, *targets_[i], t.Constant(critic_in), t.Constant(next_action)).value();
  };
  RunPair(
      side_thread_.get(), [&] { evaluate(1, pair.second); }, [&] { evaluate(0, pair.first); });
  nn::Matrix min_q = target_q[0].cwiseMin(target_q[1]);
  const float alpha = static_cast<float>(this->alpha());
  // E_pi[min Qbar(s', a') - alpha D(s')] per state (a mixture's components weighted).
  const nn::Matrix soft_value = next.PerState(min_q - alpha * next.SampleDivergence().value());
  const nn::Matrix bootstrap = (1.0f - b.done.array()).matrix().cwiseProduct(soft_value);
  const float scale = static_cast<float>(reward_scale());
  const nn::Matrix reward = scale == 1.0f ? b.reward : nn::Matrix(scale * b.reward);
  nn::Matrix y = b.discount.size() == 0 ? nn::Matrix(reward + config_.gamma() * bootstrap)
                                        : nn::Matrix(reward + b.discount.cwiseProduct(bootstrap));
  if (config_.clip_q_target() && HasDivergenceCost()) {
    y = y.array().max(static_cast<float>(SoftQLow())).min(q_bounds_.high).matrix();
  }
  return y;
}

bool SacAgent::HasDivergenceCost() const { return !config::IsEntropyMethod(config_.method()); }

double SacAgent::SoftQLow() const {
  return q_bounds_.low - alpha() * config_.kl_clamp() / (1.0 - config_.gamma());
}

double SacAgent::SoftQHigh() const {
  if (HasDivergenceCost()) return q_bounds_.high;
  const double alpha_max =
      std::max({alpha_peak_, alpha(), static_cast<double>(config_.initial_alpha())});
  const double max_entropy = action_dim_ * std::log(2.0 * static_cast<double>(ActionScale()));
  return q_bounds_.high + alpha_max * std::max(0.0, max_entropy) / (1.0 - config_.gamma());
}

bool SacAgent::OutOfBounds(const SacMetrics& m) const {
  if (!q_bounds_.bounded()) return false;
  // An entropy bonus leaves the soft Q without a lower bound.
  const double soft_low = HasDivergenceCost() ? SoftQLow() : -QBounds::kInf;
  return q_bounds_.Excludes(m.q_min, m.q_max, soft_low, SoftQHigh());
}

SacMetrics SacAgent::Update(const replay::TransitionBatch& b, nn::Rng* rng, bool update_policy) {
  SacMetrics m;
  const float alpha = static_cast<float>(this->alpha());
  // Policy (and alpha) on the current critics, which are held fixed for this step.
  if (update_policy) {
    for (auto& c : critics_) c->SetTrainable(false);
    nn::Tape tape;
    std::vector<nn::Tape> critic_tapes(num_critics());
    policy_optimizer_->ZeroGrad();
    PolicyOutput out = EvaluatePolicy(tape, b.obs, rng);
    // E_pi[alpha D - Q] per state (a mixture's components weighted), averaged over the batch.
    nn::Var q =
        PolicyQ(tape, critic_tapes, RepeatColumns(CriticInput(b.obs), out.SamplesPerState()),
                CriticAction(tape, b.obs, out.action));
    nn::Var loss = nn::Mean(out.PerState(nn::Sub(nn::Scale(out.SampleDivergence(), alpha), q)));
    tape.Backward(loss);
    for (auto& c : critics_) c->SetTrainable(true);
    policy_optimizer_->Step();
    m.policy_loss = loss.scalar();
    m.divergence = out.divergence.value().mean();
    m.prior_sharp_fraction = out.prior_sharp_fraction;
    if (!config_.fixed_alpha()) {
      // loss = alpha (delta - D).detach(); d/d log_alpha = alpha (delta - D).
      alpha_optimizer_->ZeroGrad();
      log_alpha_.grad(0, 0) = alpha * (target_divergence_ - static_cast<float>(m.divergence));
      alpha_optimizer_->Step();
      if (config_.has_alpha_max()) {
        float& log_alpha = log_alpha_.value(0, 0);
        log_alpha = std::min(log_alpha, std::log(config_.alpha_max()));
      }
    }
    alpha_peak_ = std::max(alpha_peak_, this->alpha());
    const nn::Matrix& d = out.divergence.value();
    m.divergence_std = std::sqrt((d.array() - static_cast<float>(m.divergence)).square().mean());
  }
  // Critics towards the soft target.
  {
    critic_optimizer_->ZeroGrad();
    const int n = num_critics();
    const std::pair<int, int> pair = DrawTargetPair(rng);
    const nn::Matrix critic_in = CriticInput(b.obs);
    const nn::Matrix action_in = CriticAction(b.obs, b.action);
    // loss = sum_i 0.5 MSE(Q_i, y): each term reaches only its own critic, so each is fitted
    // on its own tape. Their forward passes need no target: with SetThreads(2) they run
    // beside the policy's pass on s' that the target needs.
    std::vector<nn::Tape> fit_tapes(n);
    nn::Tape next_tape;
    std::vector<nn::Var> q_var(n);
    auto fit_forward = [&](int i) {
      nn::Tape& t = fit_tapes[i];
      q_var[i] = Q(t, *critics_[i], t.Constant(critic_in), t.Constant(action_in));
    };
    std::optional<PolicyOutput> next;
    RunPair(
        side_thread_.get(),
        [&] {
          for (int i = n - 1; i >= 0; --i) fit_forward(i);
        },
        [&] { next = EvaluatePolicy(next_tape, b.next_obs, rng); });
    const nn::Matrix y = CriticTargetFrom(b, *next, pair);
    std::vector<float> loss(n, 0.0f);
    ForEachCritic([&](int i) {
      nn::Tape& t = fit_tapes[i];
      nn::Var li = nn::Scale(nn::MseLoss(q_var[i], t.Constant(y)), 0.5f);
      t.Backward(li);
      loss[i] = li.scalar();
    });
    critic_optimizer_->Step();
    float critic_loss = loss[0];
    for (int i = 1; i < n; ++i) critic_loss += loss[i];
    m.critic_loss = critic_loss;
    m.q = q_var[0].value().mean();
    m.q_min = q_var[0].value().minCoeff();
    m.q_max = q_var[0].value().maxCoeff();
    for (int i = 1; i < n; ++i) {
      m.q_min = std::min<double>(m.q_min, q_var[i].value().minCoeff());
      m.q_max = std::max<double>(m.q_max, q_var[i].value().maxCoeff());
    }
    m.target_q = y.mean();
    m.target_q_max = y.maxCoeff();
  }
  for (int i = 0; i < num_critics(); ++i) {
    optim::PolyakUpdate(targets_[i]->Parameters(), critics_[i]->Parameters(), config_.tau());
  }
  m.alpha = this->alpha();
  return m;
}

bool SacAgent::HasMixturePrior() const {
  return prior_ != nullptr && !config::IsSkillMethodWithoutPrior(config_.method()) &&
         prior_->is_mixture();
}

nn::Vector SacAgent::ActWithPrior(std::span<const float> obs, nn::Rng* rng) {
  SPIRL_CHECK(prior_ != nullptr, "ActWithPrior needs a prior");
  return policy_->ActWithPrior(prior_, obs, rng, /*deterministic=*/false);
}

int SacAgent::MixturePriorFitSteps() const {
  if (!HasMixturePrior() || policy_->is_mixture()) return 0;  // a mixture policy copies it
  return config_.has_mixture_prior_fit_steps() ? static_cast<int>(config_.mixture_prior_fit_steps())
                                               : 2000;
}

double SacAgent::FitPolicyToPriorMode(const nn::Matrix& obs, nn::Rng* rng) {
  const int steps = MixturePriorFitSteps();
  if (steps == 0 || obs.cols() == 0) return 0.0;
  optim::Adam adam(policy_->Parameters(), optim::AdamOptions{.lr = 1e-3f});
  const int batch = static_cast<int>(std::min<Eigen::Index>(config_.batch_size(), obs.cols()));
  double loss_value = 0.0;
  for (int step = 0; step < steps; ++step) {
    nn::Matrix b(obs.rows(), batch);
    for (int i = 0; i < batch; ++i)
      b.col(i) = obs.col(rng->UniformInt(0, static_cast<int>(obs.cols()) - 1));
    nn::Tape tape;
    const model::PriorDistribution::Component mode =
        prior_->Forward(tape, tape.Constant(policy_->PriorInput(b)), /*training=*/false)
            .ModeComponent();
    adam.ZeroGrad();
    nn::DiagGaussian pi = policy_->Forward(tape, b);
    nn::Var loss = nn::Add(
        nn::MseLoss(pi.mean, tape.Constant(mode.mean)),
        nn::MseLoss(pi.log_std, tape.Constant(nn::Matrix(mode.log_std.array() +
                                                         config::PolicyInitLogStdShift(config_)))));
    tape.Backward(loss);
    adam.Step();
    loss_value = loss.scalar();
  }
  return loss_value;
}

std::vector<io::NamedTensor> SacAgent::CheckpointTensors() {
  nn::ParameterList state = policy_->State();
  for (auto& c : critics_) c->CollectParameters(&state);
  for (auto& t : targets_) t->CollectParameters(&state);
  state.push_back(&log_alpha_);
  std::vector<io::NamedTensor> tensors = nn::ValuesAsNamedTensors(state);
  for (auto& t : nn::MatricesAsNamedTensors(policy_optimizer_->State(), "optimizer/policy"))
    tensors.push_back(t);
  for (auto& t : nn::MatricesAsNamedTensors(critic_optimizer_->State(), "optimizer/critic"))
    tensors.push_back(t);
  for (auto& t : nn::MatricesAsNamedTensors(alpha_optimizer_->State(), "optimizer/alpha"))
    tensors.push_back(t);
  return tensors;
}

nn::Matrix SacAgent::AlphaPeakTensor() const {
  return nn::Matrix::Constant(1, 1, static_cast<float>(alpha_peak_));
}

void SacAgent::RestoreAlphaPeak(const nn::Matrix* stored) {
  const double peak = stored != nullptr && stored->size() == 1 ? (*stored)(0, 0) : 0.0;
  alpha_peak_ = std::max(peak, alpha());
}

std::vector<io::NamedCounter> SacAgent::CheckpointCounters() {
  std::vector<io::NamedCounter> counters;
  for (auto [optimizer, prefix] : {std::pair{policy_optimizer_.get(), "optimizer/policy"},
                                   std::pair{critic_optimizer_.get(), "optimizer/critic"},
                                   std::pair{alpha_optimizer_.get(), "optimizer/alpha"}}) {
    for (io::NamedCounter& c : io::CountersUnderPrefix(optimizer->Counters(), prefix)) {
      counters.push_back(std::move(c));
    }
  }
  return counters;
}

std::string PriorCacheLogSuffix(const SacAgent& agent) {
  const model::PriorOutputCache* cache = agent.prior_cache();
  if (cache == nullptr || cache->hits() + cache->misses() == 0) return "";
  const double rate =
      static_cast<double>(cache->hits()) / static_cast<double>(cache->hits() + cache->misses());
  char text[48];
  std::snprintf(text, sizeof(text), "  prior cache %.0f%% hits", 100.0 * rate);
  return text;
}

}  // namespace spirl::learner
