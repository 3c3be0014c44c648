#include "collect/block_stack/skill_oracle.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <span>

#include "common/nn/tape.h"

namespace spirl::collect {

TowerPlan NearestFirstTowerPlan(const envs::BlockStackEnv& env, int height) {
  const std::vector<envs::BlockCentre> blocks = env.blocks();
  std::vector<int> order(blocks.size());
  std::iota(order.begin(), order.end(), 0);
  const auto base = std::min_element(order.begin(), order.end(), [&](int a, int b) {
    return std::abs(blocks[a].y) < std::abs(blocks[b].y);
  });
  std::iter_swap(order.begin(), base);
  const double base_y = blocks[order[0]].y;
  std::stable_sort(order.begin() + 1, order.end(), [&](int a, int b) {
    return std::abs(blocks[a].y - base_y) < std::abs(blocks[b].y - base_y);
  });
  TowerPlan plan;
  plan.blocks.assign(order.begin(),
                     order.begin() + std::clamp<int>(height, 2, static_cast<int>(order.size())));
  return plan;
}

SkillOracleEpisode RunSkillOracleEpisode(envs::BlockStackEnv& env, envs::BlockStackEnv& lookahead,
                                         std::vector<TowerPlan> plan,
                                         const PickPlaceOptions& planner, uint64_t seed,
                                         model::SkillModel* skills, model::SkillExecutor* executor,
                                         OracleSkill choice) {
  SPIRL_CHECK((skills == nullptr) == (executor == nullptr),
              "RunSkillOracleEpisode: a skill model needs its executor");
  const int obs_dim = env.observation_spec().dim;
  std::vector<float> obs(obs_dim), lookahead_obs(obs_dim);
  env.WriteObservation(obs);
  std::mt19937_64 rng(seed);
  SkillOracleEpisode out;
  if (skills == nullptr) {
    PickPlacePolicy policy(std::move(plan), planner);
    while (!env.done()) {
      float action[3];
      policy.Act(env, rng, action);
      out.episode_return += env.Step(action, obs).reward;
    }
    out.stacked_blocks = env.stacked_blocks();
    out.placements = policy.placements_done();
    out.plan_finished = policy.finished();
    return out;
  }
  PickPlacePolicy policy(std::move(plan), planner);
  const int horizon = executor->horizon();
  nn::Rng prior_rng(seed);
  std::mt19937_64 phase_rng(seed);  // the real scene's policy: only its phases are used
  double nll_oracle = 0.0, nll_sampled = 0.0, component_is_mode = 0.0, component_weight = 0.0;
  int rated = 0;
  while (!env.done()) {
    // Plan the next H actions on a copy of the scene, with a copy of the policy.
    const Status copied = lookahead.CopyStateFrom(env);
    SPIRL_CHECK(copied.ok(), copied.ToString());
    lookahead.WriteObservation(lookahead_obs);
    PickPlacePolicy ahead = policy;
    nn::Tape tape;
    std::vector<nn::Var> steps;
    for (int t = 0; t < horizon; ++t) {
      nn::Matrix a(3, 1);
      float action[3] = {0.0f, 0.0f, 0.0f};
      if (!lookahead.done()) {
        ahead.Act(lookahead, rng, action);
        lookahead.Step(action, lookahead_obs);
      }
      a << action[0], action[1], action[2];  // past the episode's end: hold still
      steps.push_back(tape.Constant(a));
    }
    nn::Vector z = skills->encoder().Forward(tape, steps).mean.value().col(0);
    const model::PriorDistribution prior =
        skills->prior().Forward(tape, tape.Constant(executor->PriorInput(obs)), false);
    if (!policy.finished()) {  // once done the planner holds still, which data never shows
      nll_oracle -= prior.LogProb(tape.Constant(z)).value()(0, 0);
      nll_sampled -= prior.LogProb(prior.Sample(tape, &prior_rng)).value()(0, 0);
      ++rated;
    }
    if (choice == OracleSkill::kNearestPriorComponent) {
      SPIRL_CHECK(!prior.is_gaussian(), "the nearest prior component needs a mixture prior");
      const nn::GaussianMixture& mixture = prior.mixture();
      const nn::Matrix weights = mixture.LogWeights().value().array().exp().matrix();
      Eigen::Index heaviest = 0, nearest = 0;
      weights.col(0).maxCoeff(&heaviest);
      double best = std::numeric_limits<double>::infinity();
      for (size_t k = 0; k < mixture.components.size(); ++k) {
        const std::vector<nn::Var> decoded =
            skills->decoder().Decode(tape, mixture.components[k].mean, {});
        double error = 0.0;
        for (int t = 0; t < horizon; ++t)
          error += (decoded[t].value() - steps[t].value()).squaredNorm();
        if (error < best) {
          best = error;
          nearest = static_cast<Eigen::Index>(k);
        }
      }
      z = mixture.components[static_cast<size_t>(nearest)].mean.value().col(0);
      if (!policy.finished()) {
        component_is_mode += nearest == heaviest ? 1.0 : 0.0;
        component_weight += weights(nearest, 0);
      }
    }
    ++out.skills;
    // Execute it in the real scene; the policy's phases follow what really happens.
    executor->Begin(z);
    for (int t = 0; t < horizon && !env.done(); ++t) {
      float ignored[3];
      policy.Act(env, phase_rng, ignored);
      const nn::Vector action = executor->Action(t, obs);
      out.episode_return +=
          env.Step(std::span<const float>(action.data(), action.size()), obs).reward;
    }
  }
  out.stacked_blocks = env.stacked_blocks();
  out.placements = policy.placements_done();
  out.plan_finished = policy.finished();
  out.prior_nll_oracle = rated ? nll_oracle / rated : 0.0;
  out.prior_nll_sampled = rated ? nll_sampled / rated : 0.0;
  out.component_is_mode = rated ? component_is_mode / rated : 0.0;
  out.component_weight = rated ? component_weight / rated : 0.0;
  return out;
}

}  // namespace spirl::collect
