#include "train/prior_rollout.h"

#include <gtest/gtest.h>

#include "common/config/config_errors.h"
#include "common/model/skill_model_config.h"

namespace spirl::train {
namespace {

// An untrained maze skill model: prior over "walls" (16 rays) + "velocity", open-loop decoder.
std::unique_ptr<model::SkillModel> UntrainedMazeModel() {
  proto::SkillModelConfig c;
  c.set_horizon(5);
  c.set_latent_dim(2);
  c.set_hidden(8);
  c.set_decoder(proto::SkillModelConfig::OPEN_LOOP);
  c.set_prior(proto::SkillModelConfig::GAUSSIAN);
  c.set_prior_layers(2);
  config::ConfigErrors errors;
  model::ResolveSkillModelConfig(&c, "maze", errors);
  EXPECT_TRUE(errors.ok()) << errors.ToStatus().ToString();
  nn::Rng rng(7);
  return std::make_unique<model::SkillModel>(
      c, model::SkillModelDims{.action_dim = 2, .prior_input_dim = 18}, &rng);
}

PriorRolloutOptions Options(RolloutGoal goal, int episodes, int steps) {
  PriorRolloutOptions options;
  options.goal = goal;
  options.episodes = episodes;
  options.steps = steps;
  return options;
}

envs::MazeLayout Layout(const char* text) {
  auto layout = envs::MazeLayout::Parse(text, "test");
  EXPECT_TRUE(layout.ok()) << layout.status().ToString();
  return *layout;
}

// A 5 x 5 open field: from every free cell some cell lies exactly 3 cells of path away.
constexpr char kOpenField[] =
    "#######\n"
    "#.....#\n"
    "#.....#\n"
    "#.....#\n"
    "#.....#\n"
    "#.....#\n"
    "#######\n";

TEST(PriorRolloutTest, GoalsAtADistanceAreThatManyCellsOfPathFromTheStart) {
  auto model = UntrainedMazeModel();
  PriorRolloutOptions options = Options(RolloutGoal::kAtDistance, 12, 20);
  for (int distance : {1, 3}) {
    options.goal_distance = distance;
    auto stats = RunPriorRollouts(model.get(), Layout(kOpenField), {}, options, nullptr);
    ASSERT_TRUE(stats.ok()) << stats.status().ToString();
    ASSERT_EQ(stats->size(), 3u);
    for (const RolloutStats& s : *stats) {
      EXPECT_DOUBLE_EQ(s.goal_path_cells, distance) << RolloutPolicyName(s.policy);
      EXPECT_EQ(s.episodes, 12);
    }
  }
  // Farther than any path: the farthest cell is taken (8 cells corner to corner at most).
  options.goal_distance = 50;
  auto far = RunPriorRollouts(model.get(), Layout(kOpenField), {}, options, nullptr);
  ASSERT_TRUE(far.ok());
  EXPECT_GE((*far)[0].goal_path_cells, 4.0);
  EXPECT_LE((*far)[0].goal_path_cells, 8.0);
}

TEST(PriorRolloutTest, CountsAGoalAsReachedOnlyWithinTheGoalRadius) {
  auto model = UntrainedMazeModel();
  // The layout's S and G are 4 cells apart in a straight corridor.
  const envs::MazeLayout corridor = Layout(
      "#######\n"
      "#S...G#\n"
      "#######\n");
  // 5 steps: a ball at rest moves ~0.03 cells in 5 steps at full force.
  const PriorRolloutOptions options = Options(RolloutGoal::kLayout, 6, 5);
  envs::MazeEnvOptions env;
  env.goal_radius = 0.5;
  auto none = RunPriorRollouts(model.get(), corridor, env, options, nullptr);
  ASSERT_TRUE(none.ok()) << none.status().ToString();
  for (const RolloutStats& s : *none) {
    EXPECT_EQ(s.goal_reached, 0.0) << RolloutPolicyName(s.policy);
    EXPECT_DOUBLE_EQ(s.goal_path_cells, 4.0);
  }
  // A radius that covers the whole corridor: reached at the first step, by every policy.
  env.goal_radius = 5.0;
  auto all = RunPriorRollouts(model.get(), corridor, env, options, nullptr);
  ASSERT_TRUE(all.ok());
  for (const RolloutStats& s : *all) {
    EXPECT_EQ(s.goal_reached, 1.0) << RolloutPolicyName(s.policy);
    EXPECT_EQ(s.steps_to_goal, 1.0);
  }
}

TEST(PriorRolloutTest, RejectsALayoutWithoutGoalAndAZeroDistance) {
  auto model = UntrainedMazeModel();
  PriorRolloutOptions options = Options(RolloutGoal::kLayout, 1, 1);
  auto no_goal = RunPriorRollouts(model.get(), Layout(kOpenField), {}, options, nullptr);
  ASSERT_FALSE(no_goal.ok());
  EXPECT_NE(no_goal.status().message().find("has no start 'S' and goal 'G'"), std::string::npos);
  options.goal = RolloutGoal::kAtDistance;
  options.goal_distance = 0;
  auto zero = RunPriorRollouts(model.get(), Layout(kOpenField), {}, options, nullptr);
  ASSERT_FALSE(zero.ok());
  EXPECT_NE(zero.status().message().find("at least 1 cell"), std::string::npos);
}

}  // namespace
}  // namespace spirl::train

namespace spirl::train {
namespace {

TEST(PriorRolloutTest, ThePersistentPriorKeepsTheSampleNearestThePreviousSkill) {
  auto model = UntrainedMazeModel();
  auto executor = model::SkillExecutor::Create(model.get(), envs::MazeObservationSpec({}));
  ASSERT_TRUE(executor.ok()) << executor.status().ToString();
  nn::Rng obs_rng(3);
  const nn::Matrix obs_m = obs_rng.NormalMatrix(envs::MazeObservationSpec({}).dim, 1);
  const std::span<const float> obs(obs_m.data(), obs_m.size());
  // Without a previous skill: one plain prior sample, the same draw.
  nn::Rng a(5), b(5);
  EXPECT_EQ(PersistentPriorSample(*executor, obs, nullptr, 8, &a),
            executor->SamplePrior(obs, &b, /*deterministic=*/false));
  // The candidates: one prior pass, the draws of as many SamplePrior calls.
  nn::Rng c(6), d(6);
  const nn::Matrix columns = executor->SamplePriorColumns(obs, 5, &c);
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(nn::Vector(columns.col(i)), executor->SamplePrior(obs, &d, false)) << i;
  // With one: of the candidates, the nearest to it.
  double plain = 0, persistent = 0;
  for (int i = 0; i < 200; ++i) {
    nn::Rng r(1000 + i), q(100 + i), p(100 + i);
    const nn::Vector previous = executor->SamplePrior(obs, &r, false);
    const nn::Vector first = executor->SamplePrior(obs, &q, false);  // p's first candidate
    const nn::Vector chosen = PersistentPriorSample(*executor, obs, &previous, 16, &p);
    EXPECT_LE((chosen - previous).squaredNorm(), (first - previous).squaredNorm()) << i;
    plain += (first - previous).norm();
    persistent += (chosen - previous).norm();
  }
  EXPECT_LT(persistent, 0.6 * plain);
  // In a rollout it is a fourth policy, only when asked for.
  PriorRolloutOptions options = Options(RolloutGoal::kNone, 2, 30);
  auto three = RunPriorRollouts(model.get(), Layout(kOpenField), {}, options, nullptr);
  ASSERT_TRUE(three.ok());
  EXPECT_EQ(three->size(), 3u);
  options.persistence_candidates = 4;
  auto four = RunPriorRollouts(model.get(), Layout(kOpenField), {}, options, nullptr);
  ASSERT_TRUE(four.ok());
  ASSERT_EQ(four->size(), 4u);
  EXPECT_EQ((*four)[3].policy, RolloutPolicy::kPersistentPrior);
  EXPECT_STREQ(RolloutPolicyName((*four)[3].policy), "prior_persistent");
  EXPECT_EQ((*four)[3].episodes, 2);
  EXPECT_GT((*four)[3].path_length, 0.0);
}

}  // namespace
}  // namespace spirl::train
