#include "actor/service/n_step_assembler.h"

#include "common/status.h"

namespace spirl::actor {

NStepAssembler::NStepAssembler(int n, float gamma, int num_envs, int obs_dim, int action_dim)
    : n_(n), gamma_(gamma), obs_dim_(obs_dim), action_dim_(action_dim), windows_(num_envs) {
  SPIRL_CHECK(n >= 2, "NStepAssembler needs n >= 2 (one-step transitions need no assembly)");
  SPIRL_CHECK(gamma > 0.0f && gamma <= 1.0f, "NStepAssembler needs gamma in (0, 1]");
  SPIRL_CHECK(num_envs >= 1, "NStepAssembler needs an environment");
}

void NStepAssembler::Add(TransitionBlock* one_step, TransitionBlock* out) {
  SPIRL_CHECK(one_step->discount.empty(), "NStepAssembler::Add takes one-step transitions");
  SPIRL_CHECK(one_step->obs_dim == obs_dim_ && one_step->action_dim == action_dim_ &&
                  out->obs_dim == obs_dim_ && out->action_dim == action_dim_,
              "NStepAssembler: blocks of another observation or action size");
  const auto od = static_cast<size_t>(obs_dim_), ad = static_cast<size_t>(action_dim_);
  for (int i = 0; i < one_step->size(); ++i) {
    const auto r = static_cast<size_t>(i);
    const int env = one_step->env[r];
    SPIRL_CHECK(env >= 0 && env < static_cast<int>(windows_.size()),
                "NStepAssembler: a transition of an unknown environment");
    Skill s;
    s.obs.assign(one_step->obs.begin() + r * od, one_step->obs.begin() + (r + 1) * od);
    s.action.assign(one_step->action.begin() + r * ad, one_step->action.begin() + (r + 1) * ad);
    s.next_obs.assign(one_step->next_obs.begin() + r * od,
                      one_step->next_obs.begin() + (r + 1) * od);
    s.reward = one_step->reward[r];
    s.done = one_step->done[r] != 0.0f;
    s.env_steps = one_step->env_steps[r];
    s.policy_version = one_step->policy_version[r];
    std::deque<Skill>& window = windows_[static_cast<size_t>(env)];
    window.push_back(std::move(s));
    if (window.back().done) {
      while (!window.empty()) EmitOldest(env, out);
    } else if (static_cast<int>(window.size()) == n_) {
      EmitOldest(env, out);
    }
  }
  one_step->Clear();
}

void NStepAssembler::Flush(TransitionBlock* out) {
  for (size_t env = 0; env < windows_.size(); ++env) {
    while (!windows_[env].empty()) EmitOldest(static_cast<int>(env), out);
  }
}

int NStepAssembler::waiting() const {
  int total = 0;
  for (const auto& w : windows_) total += static_cast<int>(w.size());
  return total;
}

void NStepAssembler::EmitOldest(int env, TransitionBlock* out) {
  std::deque<Skill>& window = windows_[static_cast<size_t>(env)];
  const Skill& first = window.front();
  // The sums of TransitionRing::SampleNStep, in its order.
  float reward = first.reward;
  float discount = gamma_;
  const Skill* last = &first;
  for (size_t k = 1; k < window.size(); ++k) {
    reward += discount * window[k].reward;
    discount *= gamma_;
    last = &window[k];
  }
  out->Append(first.obs, first.action, reward, last->next_obs, last->done, first.env_steps,
              first.policy_version, env, discount);
  window.pop_front();
}

}  // namespace spirl::actor
