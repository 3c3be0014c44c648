#pragma once
// The ceiling of a skill space on block stacking: what the skills themselves can build when
// every choice of skill is perfect. Every H steps the scripted pick-and-place policy plans
// its next H actions on a copy of the scene (noise-free), the skill model's encoder turns
// them into a skill (the posterior mean) and the decoder executes that skill in the real
// scene; the policy's phases follow the real scene. With no skill model the same loop runs
// the scripted policy's own actions (the planner's ceiling). Not thread-safe.

#include <cstdint>
#include <vector>

#include "collect/block_stack/pick_place_policy.h"
#include "common/model/skill_executor.h"
#include "common/model/skill_model.h"
#include "common/status.h"
#include "envs/block_stack/block_stack_env.h"

namespace spirl::collect {

// One tower of `height` blocks for the scene as it is: the block nearest y = 0 is the base,
// the others follow nearest to it first (the 11-block row's neighbours, alternating sides).
TowerPlan NearestFirstTowerPlan(const envs::BlockStackEnv& env, int height);

// Which skill the oracle executes at each decision.
enum class OracleSkill {
  kPosterior,  // the encoder's posterior mean of the planned H actions
  // The mean of the prior's mixture component whose decoding is nearest the planned actions
  // (squared error): perfect choices restricted to the prior's own components, the best a
  // policy that picks one of them per state can do. Needs a mixture prior.
  kNearestPriorComponent,
};

// What one oracle episode built.
struct SkillOracleEpisode {
  double stacked_blocks = 0.0;  // the environment's metric at the end of the episode
  double episode_return = 0.0;  // the environment's reward summed over the episode
  int placements = 0;           // the plan's placements put down where planned
  bool plan_finished = false;   // every placement done or failed before the episode ended
  int skills = 0;               // H-step skills executed (0 without a skill model)
  // Mean over the skills chosen before the plan finished (after it the planner holds still,
  // which the data never shows) of -log p(z | s) for the oracle's z and for one z ~ p(z | s)
  // at the same states: how far outside the prior's choices the perfect choices lie (nats).
  double prior_nll_oracle = 0.0;
  double prior_nll_sampled = 0.0;
  // kNearestPriorComponent: the share of those skills whose chosen component is the
  // heaviest one (the prior's mode), and the component's mean weight.
  double component_is_mode = 0.0;
  double component_weight = 0.0;
};

// Runs one episode of `env` (already Reset, and possibly pre-arranged) to its end with the
// plan. `skills` and `executor` may both be null: the scripted actions are then executed
// directly. `planner` sets the policy's options (its action_noise is the executed noise when
// there is no skill model, ignored otherwise: the look-ahead plans noise-free). `lookahead`
// must be another scene with `env`'s options and model.
SkillOracleEpisode RunSkillOracleEpisode(envs::BlockStackEnv& env, envs::BlockStackEnv& lookahead,
                                         std::vector<TowerPlan> plan,
                                         const PickPlaceOptions& planner, uint64_t seed,
                                         model::SkillModel* skills, model::SkillExecutor* executor,
                                         OracleSkill choice = OracleSkill::kPosterior);

}  // namespace spirl::collect
