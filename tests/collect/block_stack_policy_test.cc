// PickPlacePolicy: builds a planned tower in a hand-made scene, and mostly succeeds under
// the collection's action noise.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "collect/block_stack/block_stack_collector.h"
#include "collect/block_stack/pick_place_policy.h"

namespace spirl::collect {
namespace {

TEST(PickPlacePolicyTest, BuildsATowerOfThreeInATestSceneAndItKeepsStanding) {
  envs::BlockStackEnvOptions options;
  options.num_blocks = 5;  // a row: y = -0.24, -0.12, 0, 0.12, 0.24
  options.episode_length = 400;
  auto env = envs::BlockStackEnv::Create(options).value();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  env->PlaceBlock(4, 0.45, 0.025);  // move the far block away from the tower's path
  PickPlaceOptions policy_options;
  policy_options.action_noise = 0.0;
  // Block 0 (y = -0.24) onto block 2 (y = 0), then block 4 (y = 0.45) onto block 0.
  PickPlacePolicy policy({TowerPlan{{2, 0, 4}}}, policy_options);
  std::mt19937_64 rng(1);
  int t = 0;
  float action[3];
  for (; t < 400 && !policy.finished(); ++t) {
    policy.Act(*env, rng, action);
    ASSERT_FALSE(env->Step(action, obs).done) << "step " << t;
  }
  ASSERT_TRUE(policy.finished()) << "plan unfinished after " << t << " steps";
  EXPECT_EQ(policy.towers_built(), 1);
  EXPECT_EQ(policy.placements_done(), 2);
  EXPECT_LT(t, 250);
  for (int k = 0; k < 50; ++k) {
    policy.Act(*env, rng, action);  // finished: holds still with open fingers
    env->Step(action, obs);
  }
  // Both placed blocks were grasped, so the tower counts: a base with two placed blocks
  // scores 2 (the grasp-gated height in block sizes, at the end).
  EXPECT_TRUE(env->grasped(0));
  EXPECT_TRUE(env->grasped(4));
  EXPECT_FALSE(env->grasped(2));  // the base was never picked up
  EXPECT_NEAR(env->stacked_blocks(), 2.0, 0.05);
  EXPECT_EQ(env->episode_score(), env->stacked_blocks());
  EXPECT_NEAR(env->block(4).y, env->block(2).y, 0.02);
  EXPECT_NEAR(env->block(4).z, 0.125, 0.005);
}

TEST(PickPlacePolicyTest, MostTowersAreBuiltUnderTheCollectionsActionNoise) {
  BlockStackCollectOptions options;  // defaults: 5 random blocks, noise 0.1, towers 2..4
  auto env = envs::BlockStackEnv::Create(BlockStackCollectEnvOptions(options)).value();
  int attempted = 0, built = 0;
  for (int e = 0; e < 12; ++e) {
    const BlockStackEpisodeResult r = RunBlockStackEpisode(options, e, *env);
    EXPECT_FALSE(r.physics_failed);
    EXPECT_LE(r.episode.length(), options.max_steps);
    attempted += r.towers_attempted;
    built += r.towers_built;
  }
  ASSERT_GE(attempted, 12);
  EXPECT_GE(built, 0.85 * attempted) << built << " of " << attempted;
}

TEST(PickPlacePolicyTest, ViaPointsRaiseTheTravelMovesAndTheTowersAreStillBuiltWithoutNoise) {
  // The reference's way of varying demonstrations: no action noise, a random via point on
  // each travel move. Same scenes with and without: the via points change the paths (the
  // gripper climbs and descends more on the way), the towers still stand.
  BlockStackCollectOptions straight;
  straight.policy.action_noise = 0.0;
  straight.placements = 2;
  straight.prestacked_max = 2;
  straight.env.placement_half_width = 0.3;
  BlockStackCollectOptions via = straight;
  via.policy.via_point_offset = 0.2;
  auto env = envs::BlockStackEnv::Create(BlockStackCollectEnvOptions(straight)).value();
  const int obs_dim = env->observation_spec().dim;
  const int z = env->observation_spec().Find("gripper_position")->offset + 2;
  int attempted = 0, built = 0, episodes_travelling_more = 0;
  for (int e = 0; e < 10; ++e) {
    const BlockStackEpisodeResult a = RunBlockStackEpisode(straight, e, *env);
    const BlockStackEpisodeResult b = RunBlockStackEpisode(via, e, *env);
    EXPECT_FALSE(b.physics_failed);
    attempted += b.towers_attempted;
    built += b.towers_built;
    auto climbed = [&](const BlockStackEpisodeResult& r) {  // total vertical travel (m)
      float sum = 0.0f;
      for (int t = 1; t < r.episode.length(); ++t) {
        sum += std::abs(r.episode.observation(t, obs_dim)[z] -
                        r.episode.observation(t - 1, obs_dim)[z]);
      }
      return sum;
    };
    if (climbed(b) > climbed(a) + 0.02f) ++episodes_travelling_more;
  }
  EXPECT_GE(episodes_travelling_more, 7);
  ASSERT_GE(attempted, 10);
  EXPECT_GE(built, 0.9 * attempted) << built << " of " << attempted;
}

TEST(PickPlacePolicyTest, RandomPlanUsesEachBlockOnceInTowersOfTheAskedHeights) {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const std::vector<TowerPlan> plan = PickPlacePolicy::RandomPlan(5, 2, 4, rng);
    ASSERT_FALSE(plan.empty());
    std::set<int> used;
    for (const TowerPlan& tower : plan) {
      EXPECT_GE(tower.blocks.size(), 2u);
      EXPECT_LE(tower.blocks.size(), 4u);
      for (int b : tower.blocks) EXPECT_TRUE(used.insert(b).second) << "block " << b << " twice";
    }
    EXPECT_GE(used.size(), 4u);  // at most one block is left over
  }
}

}  // namespace
}  // namespace spirl::collect
