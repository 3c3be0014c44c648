#include "common/config/train_config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <span>
#include <string>

#include "common/config/run_config.h"

namespace spirl::config {

bool IsSkillMethod(proto::SacMethod method) {
  return method == proto::SPIRL || method == proto::SSP_NO_PRIOR || method == proto::SSP_ENTROPY;
}
bool IsSkillMethodWithoutPrior(proto::SacMethod method) {
  return method == proto::SSP_NO_PRIOR || method == proto::SSP_ENTROPY;
}
bool UsesFlatPrior(proto::SacMethod method) {
  return method == proto::FLAT_PRIOR || method == proto::BC_SAC;
}
float PriorLogStdShift(const proto::SacAgentConfig& agent) {
  return agent.has_prior_temperature() ? std::log(agent.prior_temperature()) : 0.0f;
}

float PolicyInitLogStdShift(const proto::SacAgentConfig& agent) {
  return agent.has_policy_init_temperature() ? std::log(agent.policy_init_temperature()) : 0.0f;
}

double PolicyInitKl(const proto::SacAgentConfig& agent, int latent_dim) {
  if (!agent.has_policy_init_temperature()) return 0.0;
  const double t = agent.policy_init_temperature();
  return latent_dim * (t * t / 2.0 - std::log(t) - 0.5);
}

bool HasPriorShapedPolicy(proto::SacMethod method) { return method != proto::FLAT_SAC; }
bool HasPretrainedPrior(proto::SacMethod method) {
  return HasPriorShapedPolicy(method) && !IsSkillMethodWithoutPrior(method);
}
bool IsEntropyMethod(proto::SacMethod method) {
  return method == proto::FLAT_SAC || method == proto::BC_SAC || method == proto::SSP_ENTROPY;
}
bool IsKlSkillMethod(proto::SacMethod method) {
  return IsSkillMethod(method) && !IsEntropyMethod(method);
}
bool IsKlMethod(proto::SacMethod method) { return !IsEntropyMethod(method); }

std::string MethodNames(bool (*holds)(proto::SacMethod)) {
  std::string names;
  const google::protobuf::EnumDescriptor* methods = proto::SacMethod_descriptor();
  for (int i = 0; i < methods->value_count(); ++i) {
    const auto method = static_cast<proto::SacMethod>(methods->value(i)->number());
    if (method == proto::SAC_METHOD_DEFAULT || !holds(method)) continue;
    names += (names.empty() ? "" : ", ") + methods->value(i)->name();
  }
  return names;
}

void CheckSkillBox(std::span<const float> low, std::span<const float> high,
                   const ConfigErrors& errors) {
  if (low.empty() || low.size() != high.size()) {
    errors.Add("skill_low",
               "SKILL_SQUASH_BOX needs skill_low and skill_high, one entry per "
               "latent dimension each (`spirl skill-range` prints them); got " +
                   std::to_string(low.size()) + " and " + std::to_string(high.size()));
  }
  for (size_t d = 0; d < std::min(low.size(), high.size()); ++d) {
    if (!std::isfinite(low[d]) || !std::isfinite(high[d]) || !(low[d] < high[d])) {
      errors.Add("skill_low", "dimension " + std::to_string(d) + ": [" + std::to_string(low[d]) +
                                  ", " + std::to_string(high[d]) +
                                  "] is not a finite interval with skill_low < skill_high");
    }
  }
}

bool IsKlOnlySkillSquash(proto::SkillSquash squash) {
  return squash == proto::SKILL_SQUASH_SCALED_TANH || squash == proto::SKILL_SQUASH_BOX;
}

std::vector<std::string> SwitchMethod(proto::TrainConfig* config, proto::SacMethod method) {
  proto::SacAgentConfig* agent = config->mutable_agent();
  const proto::SacMethod before =
      agent->method() == proto::SAC_METHOD_DEFAULT ? proto::SPIRL : agent->method();
  agent->set_method(method);
  std::vector<std::string> cleared;
  const std::string from = proto::SacMethod_Name(before), to = proto::SacMethod_Name(method);
  if (IsKlOnlySkillSquash(agent->skill_squash()) && !IsKlSkillMethod(method)) {
    cleared.push_back("agent.skill_squash " + proto::SkillSquash_Name(agent->skill_squash()) +
                      " applies to the KL skill methods only (" + MethodNames(IsKlSkillMethod) +
                      "); cleared for " + to);
    agent->clear_skill_squash();
    agent->clear_skill_low();
    agent->clear_skill_high();
  }
  if (IsEntropyMethod(before) == IsEntropyMethod(method)) return cleared;
  if (agent->has_target_divergence()) {
    char value[32];
    std::snprintf(value, sizeof(value), "%g", agent->target_divergence());
    cleared.push_back("agent.target_divergence " + std::string(value) + " was " + from +
                      "'s target (" + (IsEntropyMethod(before) ? "of log pi" : "a KL") + "); " +
                      to + " uses its own default");
    agent->clear_target_divergence();
  }
  if (IsEntropyMethod(method) && agent->kl_estimate() != proto::KL_ESTIMATE_DEFAULT) {
    cleared.push_back("agent.kl_estimate " + proto::KlEstimate_Name(agent->kl_estimate()) +
                      " applies to the KL methods only; cleared for " + to);
    agent->clear_kl_estimate();
  }
  if (IsEntropyMethod(method) && agent->clip_q_target()) {
    cleared.push_back(
        "agent.clip_q_target applies to the KL methods only (an entropy bonus "
        "leaves the soft Q without a lower bound); cleared for " +
        to);
    agent->clear_clip_q_target();
  }
  return cleared;
}

void ResolveSacAgentConfig(proto::SacAgentConfig* c, ConfigErrors errors) {
  if (c->method() == proto::SAC_METHOD_DEFAULT) c->set_method(proto::SPIRL);
  if (c->gamma() == 0) c->set_gamma(0.99f);
  if (c->tau() == 0) c->set_tau(5e-3f);
  if (c->learning_rate() == 0) c->set_learning_rate(3e-4f);
  if (c->batch_size() == 0) c->set_batch_size(256);
  if (c->critic_hidden().empty()) {
    c->add_critic_hidden(256);
    c->add_critic_hidden(256);
  }
  if (c->flat_policy_hidden().empty()) {
    c->add_flat_policy_hidden(256);
    c->add_flat_policy_hidden(256);
  }
  if (c->initial_alpha() == 0) c->set_initial_alpha(1.0f);
  if (c->kl_samples() == 0) c->set_kl_samples(10);
  if (c->kl_clamp() == 0) c->set_kl_clamp(100.0f);
  if (c->skill_scale() == 0) c->set_skill_scale(2.0f);
  // kl_estimate stays KL_ESTIMATE_DEFAULT (= KL_SAMPLED) when unset, so that configs from
  // before the field keep their fingerprint (common/config/service_config.h).
  if (c->policy_extra_obs_parts().empty() && !c->no_policy_extra_obs() &&
      HasPriorShapedPolicy(c->method())) {
    c->add_policy_extra_obs_parts("position");
  }
  errors.RequireInRange("gamma", c->gamma(), 0.0f, 1.0f);
  errors.RequireInRange("tau", c->tau(), 0.0f, 1.0f);
  errors.RequireInRange("learning_rate", c->learning_rate(), 1e-7f, 1.0f);
  if (c->has_policy_learning_rate())
    errors.RequireInRange("policy_learning_rate", c->policy_learning_rate(), 1e-7f, 1.0f);
  errors.RequireInRange<uint32_t>("batch_size", c->batch_size(), 1, 1 << 16);
  errors.RequirePositive("initial_alpha", c->initial_alpha());
  errors.RequireInRange<uint32_t>("kl_samples", c->kl_samples(), 1, 1000);
  if (c->has_mixture_prior_fit_steps()) {
    errors.RequireInRange<uint32_t>("mixture_prior_fit_steps", c->mixture_prior_fit_steps(), 0,
                                    1000000);
  }
  if (c->has_prior_cache_entries()) {
    const uint32_t n = c->prior_cache_entries();
    if ((n & (n - 1)) != 0 || n > (1u << 24))
      errors.Add("prior_cache_entries",
                 "must be 0 or a power of two up to 16777216, got " + std::to_string(n));
  }
  if (c->mixture_policy() && c->method() != proto::SPIRL) {
    errors.Add("mixture_policy", "is for SPIRL with a Gaussian-mixture prior, not " +
                                     proto::SacMethod_Name(c->method()));
  }
  if (c->mixture_policy() && c->kl_estimate() == proto::KL_ANALYTIC) {
    errors.Add("mixture_policy",
               "a mixture policy's KL has no closed form; use kl_estimate KL_SAMPLED");
  }
  errors.RequirePositive("kl_clamp", c->kl_clamp());
  // Unset stays unset (1): resolving it would change every config's fingerprint.
  if (c->has_reward_scale()) errors.RequirePositive("reward_scale", c->reward_scale());
  if (c->critic_prior_log_prob() && c->method() != proto::SPIRL) {
    errors.Add("critic_prior_log_prob",
               "reads the skill prior's log-density: it is for SPIRL, not " +
                   proto::SacMethod_Name(c->method()));
  }
  if (c->policy_spread_from_prior() && !c->mixture_policy()) {
    errors.Add("policy_spread_from_prior",
               "keeps a mixture policy's components at the prior's spread: set mixture_policy");
  }
  if (c->has_policy_init_temperature()) {
    const float t = c->policy_init_temperature();
    if (!(t > 0.0f && t <= 1.0f)) {
      errors.Add("policy_init_temperature", "must be in (0, 1], got " + std::to_string(t));
    } else if (!HasPretrainedPrior(c->method())) {
      errors.Add("policy_init_temperature",
                 "sharpens a prior-initialised policy (SPIRL, FLAT_PRIOR, BC_SAC), not " +
                     proto::SacMethod_Name(c->method()));
    }
  }
  if (c->has_prior_temperature()) {
    const float t = c->prior_temperature();
    if (!(t > 0.0f && t <= 1.0f)) {
      errors.Add("prior_temperature", "must be in (0, 1], got " + std::to_string(t));
    } else if (!HasPretrainedPrior(c->method())) {
      errors.Add("prior_temperature", "sharpens a pretrained prior (" +
                                          MethodNames(HasPretrainedPrior) + "); " +
                                          proto::SacMethod_Name(c->method()) + " has none");
    }
  }
  if (c->has_policy_critic_pessimism()) {
    const float k = c->policy_critic_pessimism();
    if (!(k >= 0.0f && k <= 10.0f))
      errors.Add("policy_critic_pessimism", "must be in [0, 10], got " + std::to_string(k));
  }
  if (c->has_num_critics() && (c->num_critics() < 2 || c->num_critics() > 10))
    errors.Add("num_critics", "must be in [2, 10], got " + std::to_string(c->num_critics()));
  errors.RequirePositive("skill_scale", c->skill_scale());
  if (IsKlOnlySkillSquash(c->skill_squash()) && !IsKlSkillMethod(c->method())) {
    errors.Add("skill_squash", proto::SkillSquash_Name(c->skill_squash()) +
                                   " is for the KL skill methods (" + MethodNames(IsKlSkillMethod) +
                                   "), not " + proto::SacMethod_Name(c->method()));
  }
  if (c->skill_squash() == proto::SKILL_SQUASH_BOX) {
    CheckSkillBox({c->skill_low().data(), static_cast<size_t>(c->skill_low_size())},
                  {c->skill_high().data(), static_cast<size_t>(c->skill_high_size())}, errors);
  } else if (c->skill_low_size() > 0 || c->skill_high_size() > 0) {
    errors.Add("skill_low", "skill_low / skill_high are SKILL_SQUASH_BOX's box; skill_squash is " +
                                proto::SkillSquash_Name(c->skill_squash()));
  }
  if (c->has_alpha_max()) {
    errors.RequirePositive("alpha_max", c->alpha_max());
    if (c->alpha_max() < c->initial_alpha())
      errors.Add("alpha_max",
                 "is below initial_alpha (" + std::to_string(c->initial_alpha()) + ")");
  }
  if (c->has_q_max() && c->has_q_min() && !(c->q_min() < c->q_max()))
    errors.Add("q_min", "must be below q_max");
  if (c->has_q_max() && !std::isfinite(c->q_max())) errors.Add("q_max", "must be finite");
  if (c->has_q_min() && !std::isfinite(c->q_min())) errors.Add("q_min", "must be finite");
  for (uint32_t h : c->critic_hidden())
    errors.RequireInRange<uint32_t>("critic_hidden", h, 1, 8192);
}

StatusOr<std::string> TrainDomain(const proto::TrainConfig& c) {
  std::string domain = c.domain();
  if (domain.empty() && c.has_kitchen() && !c.has_block_stack()) domain = kKitchenDomain;
  if (domain.empty()) domain = c.has_block_stack() ? kBlockStackDomain : kMazeDomain;
  if (domain != kKitchenDomain && c.has_kitchen()) {
    return InvalidArgumentError("kitchen: is set but domain is \"" + domain +
                                "\" (a config has one task: `env` for the maze, `block_stack` for "
                                "block stacking or `kitchen` for the kitchen)");
  }
  if (domain == kMazeDomain) {
    if (c.has_block_stack()) {
      return InvalidArgumentError(
          "block_stack: is set but domain is \"maze\" (a config has one task: "
          "`env` for the maze or `block_stack` for block stacking)");
    }
    return domain;
  }
  if (domain == kBlockStackDomain) {
    if (c.has_env()) {
      return InvalidArgumentError(
          "env: the maze task is set but domain is \"block_stack\" (a config has "
          "one task: `env` for the maze or `block_stack` for block stacking)");
    }
    return domain;
  }
  if (domain == kKitchenDomain) {
    if (c.has_env() || c.has_block_stack()) {
      return InvalidArgumentError(
          std::string(c.has_env() ? "env" : "block_stack") +
          ": another domain's task is set but domain is \"kitchen\" (a config "
          "has one task: `kitchen` for the kitchen)");
    }
    return domain;
  }
  return InvalidArgumentError("domain: unknown domain \"" + domain +
                              "\" (known: \"maze\", \"block_stack\", \"kitchen\")");
}

Status ValidateTrainConfig(proto::TrainConfig* c) {
  ConfigErrors errors;
  ValidateRunConfig(c->mutable_run(), errors.Nested("run"));
  StatusOr<std::string> domain = TrainDomain(*c);
  if (!domain.ok()) return domain.status();
  // Block stacking: the policy sees the block positions beside the prior's inputs (the
  // prior is trained on fewer blocks than the task has, so it sees the gripper only).
  if (*domain == kBlockStackDomain && c->agent().policy_extra_obs_parts().empty() &&
      !c->agent().no_policy_extra_obs() &&
      HasPriorShapedPolicy(
          c->agent().method() == proto::SAC_METHOD_DEFAULT ? proto::SPIRL : c->agent().method())) {
    c->mutable_agent()->add_policy_extra_obs_parts("blocks");
  }
  // Kitchen: the prior sees the whole observation (data and task share it), so the policy
  // needs no extra parts (the maze default "position" does not exist there).
  if (*domain == kKitchenDomain && c->agent().policy_extra_obs_parts().empty())
    c->mutable_agent()->set_no_policy_extra_obs(true);
  ResolveSacAgentConfig(c->mutable_agent(), errors.Nested("agent"));
  if (IsSkillMethod(c->agent().method())) errors.RequireNonEmpty("skill_model", c->skill_model());
  if (UsesFlatPrior(c->agent().method())) errors.RequireNonEmpty("flat_prior", c->flat_prior());
  if (*domain == kMazeDomain && c->env().layout().empty()) c->mutable_env()->set_layout("demo");
  if (*domain == kBlockStackDomain) c->mutable_block_stack();  // present: one canonical form
  if (*domain == kKitchenDomain) c->mutable_kitchen();
  if (c->env_steps() == 0) c->set_env_steps(300000);
  if (c->warmup_transitions() == 0) c->set_warmup_transitions(5000);
  if (c->replay_capacity() == 0) c->set_replay_capacity(100000);
  if (c->updates_per_transition() == 0) c->set_updates_per_transition(1);
  if (c->eval_every() == 0) c->set_eval_every(20000);
  if (c->eval_episodes() == 0) c->set_eval_episodes(5);
  if (c->checkpoint_every() == 0) c->set_checkpoint_every(50000);
  errors.RequireInRange<uint64_t>("replay_capacity", c->replay_capacity(), 1, 100000000);
  errors.RequireInRange<uint32_t>("updates_per_transition", c->updates_per_transition(), 1, 1000);
  errors.RequireInRange<uint32_t>("n_step_targets", c->n_step_targets(), 0, 100);
  if (c->bootstrap_at_time_limit() && c->n_step_targets() > 1) {
    errors.Add("bootstrap_at_time_limit",
               "needs one-step targets (n_step_targets " + std::to_string(c->n_step_targets()) +
                   "): a k-step sum would run on past the time limit into the next episode");
  }
  return errors.ToStatus();
}

}  // namespace spirl::config
