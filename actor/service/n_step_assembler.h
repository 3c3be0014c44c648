#pragma once
// NStepAssembler: turns an actor's one-step (one-skill) transitions into the n-step
// transitions of train.n_step_targets, per environment, before they are sent.
//   transition t of env e waits until t + 1 .. t + n - 1 of e are in, then leaves as
//   obs_t, action_t, R_t + gamma R_t+1 + ... + gamma^(n-1) R_t+n-1, next_obs and done of
//   t + n - 1, discount gamma^n, env_steps and policy_version of t;
//   a done transition (goal or time limit) ends the windows it is in: every transition
//   waiting in e leaves at once with the k <= n skills up to it and done = 1;
//   Flush() (the actor stops) sends what still waits with the k it has and done = 0.
// So each skill is sent once, as the start of one transition, and the targets are
// TransitionRing::SampleNStep's (same sums in the same float order): `spirl train` and the
// service train on the same n-step targets.
// Threading: not thread-safe (one actor loop owns it).

#include <cstdint>
#include <deque>
#include <vector>

#include "actor/service/transition_block.h"

namespace spirl::actor {

class NStepAssembler {
 public:
  // n >= 2 skills per transition, gamma in (0, 1], environments 0 .. num_envs - 1.
  NStepAssembler(int n, float gamma, int num_envs, int obs_dim, int action_dim);

  // Takes every transition of `one_step` (one-step, env-tagged; it is left empty) and
  // appends the n-step transitions that became complete to `out`, in the order their
  // windows completed.
  void Add(TransitionBlock* one_step, TransitionBlock* out);
  // Appends every waiting transition, truncated to what its environment has so far.
  void Flush(TransitionBlock* out);

  int waiting() const;  // one-step transitions held back, over all environments

 private:
  struct Skill {
    std::vector<float> obs, action, next_obs;
    float reward = 0.0f;
    bool done = false;
    uint32_t env_steps = 0;
    uint64_t policy_version = 0;
  };
  // Sends env's oldest waiting skill extended by the others waiting (all of them), then
  // drops it from the window.
  void EmitOldest(int env, TransitionBlock* out);

  int n_;
  float gamma_;
  int obs_dim_, action_dim_;
  std::vector<std::deque<Skill>> windows_;  // per environment, oldest first
};

}  // namespace spirl::actor
