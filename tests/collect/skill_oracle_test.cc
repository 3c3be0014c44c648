// The block-stacking skill oracle: its tower plan, its scripted way builds the plan on the
// task's row, and with the shipped skill model its skills place blocks where the plan says.
#include "collect/block_stack/skill_oracle.h"

#include <gtest/gtest.h>

#include <string>

#include "common/model/skill_model_io.h"

namespace spirl::collect {
namespace {

std::unique_ptr<envs::BlockStackEnv> MakeEnv(const envs::BlockStackEnvOptions& options) {
  auto env = envs::BlockStackEnv::Create(options);
  EXPECT_TRUE(env.ok()) << env.status().ToString();
  return std::move(env).value();
}

TEST(SkillOracleTest, TheTowerPlanStartsAtTheCentreBlockAndTakesItsNeighboursNearestFirst) {
  auto env = MakeEnv({});  // the task: 11 blocks in a row 0.12 m apart, block 5 at y = 0
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  const TowerPlan plan = NearestFirstTowerPlan(*env, 5);
  ASSERT_EQ(plan.blocks.size(), 5u);
  EXPECT_EQ(plan.blocks[0], 5);
  EXPECT_EQ(plan.first, 1);
  // Then both neighbours at 0.12 m, then both at 0.24 m, in either order.
  EXPECT_EQ(plan.blocks[1] + plan.blocks[2], 4 + 6);
  EXPECT_EQ(std::abs(plan.blocks[1] - plan.blocks[2]), 2);
  EXPECT_EQ(plan.blocks[3] + plan.blocks[4], 3 + 7);
}

TEST(SkillOracleTest, TheScriptedWayBuildsThePlannedTowerOnTheTasksRow) {
  envs::BlockStackEnvOptions options;
  options.episode_length = 700;
  auto env = MakeEnv(options);
  auto lookahead = MakeEnv(options);
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  PickPlaceOptions planner;
  planner.action_noise = 0.0;
  const SkillOracleEpisode out = RunSkillOracleEpisode(
      *env, *lookahead, {NearestFirstTowerPlan(*env, 4)}, planner, 1, nullptr, nullptr);
  EXPECT_TRUE(out.plan_finished);
  EXPECT_EQ(out.placements, 3);
  EXPECT_NEAR(out.stacked_blocks, 3.0, 0.05);
  EXPECT_EQ(out.skills, 0);
  EXPECT_EQ(env->step_count(), 700);  // run to the episode's end
}

TEST(SkillOracleTest, TheShippedSkillModelsOracleSkillsPlaceBlocksAndThePriorRatesThem) {
  auto loaded =
      model::LoadSkillModel(std::string(SPIRL_SOURCE_DIR) + "/results/block_stack/skill_model");
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  envs::BlockStackEnvOptions options;
  options.episode_length = 500;
  auto env = MakeEnv(options);
  auto lookahead = MakeEnv(options);
  auto executor = model::SkillExecutor::Create(loaded->model.get(), env->observation_spec());
  ASSERT_TRUE(executor.ok()) << executor.status().ToString();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  const SkillOracleEpisode out = RunSkillOracleEpisode(
      *env, *lookahead, {NearestFirstTowerPlan(*env, 3)}, {}, 1, loaded->model.get(), &*executor);
  EXPECT_EQ(out.skills, 50);  // 500 steps, H = 10
  EXPECT_GE(out.placements, 1);
  EXPECT_GE(out.stacked_blocks, 1.0);
  EXPECT_TRUE(std::isfinite(out.prior_nll_oracle));
  EXPECT_TRUE(std::isfinite(out.prior_nll_sampled));
  EXPECT_EQ(out.component_weight, 0.0);  // only the component way reports these
  // Perfect choices among the mixture's component means instead: the executed skills are
  // the components', so their weights are reported (a share of 1 would be the prior's mode
  // every time), and they place less than the posterior's exact skills.
  env->Reset(0, obs);
  const SkillOracleEpisode component =
      RunSkillOracleEpisode(*env, *lookahead, {NearestFirstTowerPlan(*env, 3)}, {}, 1,
                            loaded->model.get(), &*executor, OracleSkill::kNearestPriorComponent);
  EXPECT_EQ(component.skills, 50);
  EXPECT_GT(component.component_weight, 0.0);
  EXPECT_LE(component.component_weight, 1.0);
  EXPECT_GE(component.component_is_mode, 0.0);
  EXPECT_LT(component.component_is_mode, 1.0);
  EXPECT_LT(component.stacked_blocks, out.stacked_blocks);
}

}  // namespace
}  // namespace spirl::collect
