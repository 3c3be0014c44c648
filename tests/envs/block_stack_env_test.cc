// BlockStackEnv: observation layout, tower reward on hand-placed scenes, determinism, long
// random rollouts, and the episode-ending rules.
#include "envs/block_stack/block_stack_env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "env_spec/block_stack/block_stack_env_config.h"

namespace spirl::envs {
namespace {

std::unique_ptr<BlockStackEnv> MakeEnv(BlockStackEnvOptions options = {}) {
  auto env = BlockStackEnv::Create(options);
  EXPECT_TRUE(env.ok()) << env.status().ToString();
  return std::move(env).value();
}

const float kHold[3] = {0.0f, 0.0f, -1.0f};  // stay put, fingers open

TEST(BlockStackEnvTest, ObservationIsThePapers41DimensionsForElevenBlocksThenTheLocalView) {
  auto env = MakeEnv();
  const ObsSpec& spec = env->observation_spec();
  ASSERT_EQ(spec.dim, 41 + 8);
  EXPECT_EQ(spec.ToString(),
            "gripper_position:3,gripper_velocity:3,gripper_angle:1,finger_opening:1,blocks:33,"
            "nearby_blocks:8");
  EXPECT_EQ(env->action_spec().dim, 3);
  std::vector<float> obs(spec.dim);
  env->Reset(0, obs);
  EXPECT_FLOAT_EQ(obs[1], 0.0f);      // gripper y
  EXPECT_FLOAT_EQ(obs[2], 0.3f);      // gripper z
  EXPECT_NEAR(obs[7], 0.094f, 1e-6);  // open fingers: 4 mm + 2 x 45 mm
  for (int i = 0; i < 11; ++i) {
    EXPECT_EQ(obs[8 + 3 * i], 0.0f) << "block " << i << " x";
    EXPECT_NEAR(obs[9 + 3 * i], (i - 5) * 0.12f, 1e-6) << "block " << i << " y";
    EXPECT_NEAR(obs[10 + 3 * i], 0.025f, 1e-6) << "block " << i << " z";
  }
  // The gripper is above block 5 (y = 0): nearest is block 5, then blocks 4 and 6 at
  // +-0.12 (equal distance: the lower index first), then block 3 at -0.24.
  const float* view = obs.data() + 41;
  const float expected_dy[4] = {0.0f, -0.12f, 0.12f, -0.24f};
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(view[2 * j], expected_dy[j], 1e-6) << "nearby block " << j << " dy";
    EXPECT_NEAR(view[2 * j + 1], 0.025f - 0.3f, 1e-6) << "nearby block " << j << " dz";
  }
  // The observation follows the state: move the gripper and block 3 by hand.
  env->PlaceGripper(-0.2, 0.4, 0.06);
  env->PlaceBlock(3, 0.33, 0.2);
  env->WriteObservation(obs);
  EXPECT_FLOAT_EQ(obs[1], -0.2f);
  EXPECT_FLOAT_EQ(obs[2], 0.4f);
  EXPECT_NEAR(obs[7], 0.06f, 1e-6);
  EXPECT_FLOAT_EQ(obs[9 + 9], 0.33f);
  EXPECT_FLOAT_EQ(obs[10 + 9], 0.2f);
  // Now block 4 (y = -0.12) is nearest, then 2 (-0.36), 5 (0.0) and 1 (-0.48); block 3,
  // lifted to (0.33, 0.2), is farther than all of them.
  const float moved_dy[4] = {-0.12f + 0.2f, -0.36f + 0.2f, 0.0f + 0.2f, -0.48f + 0.2f};
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(view[2 * j], moved_dy[j], 1e-6) << "nearby block " << j << " dy";
    EXPECT_NEAR(view[2 * j + 1], 0.025f - 0.4f, 1e-6) << "nearby block " << j << " dz";
  }
}

TEST(BlockStackEnvTest, TheLocalViewReadsTheSameForAnyNumberOfBlocksAndCanBeTurnedOff) {
  // Two scenes that agree near the gripper: 5 blocks and 11 blocks in rows of equal spacing.
  BlockStackEnvOptions five;
  five.num_blocks = 5;
  auto small = MakeEnv(five);
  auto large = MakeEnv();
  std::vector<float> a(small->observation_spec().dim), b(large->observation_spec().dim);
  small->Reset(0, a);
  large->Reset(0, b);
  const ObsPart* va = small->observation_spec().Find("nearby_blocks");
  const ObsPart* vb = large->observation_spec().Find("nearby_blocks");
  ASSERT_NE(va, nullptr);
  ASSERT_NE(vb, nullptr);
  ASSERT_EQ(va->size, vb->size);
  for (int j = 0; j < va->size; ++j) EXPECT_FLOAT_EQ(a[va->offset + j], b[vb->offset + j]) << j;

  BlockStackEnvOptions off;
  off.nearby_blocks = 0;
  auto plain = MakeEnv(off);
  EXPECT_EQ(plain->observation_spec().dim, 41);
  EXPECT_EQ(plain->observation_spec().Find("nearby_blocks"), nullptr);
  BlockStackEnvOptions negative;
  negative.nearby_blocks = -1;
  EXPECT_FALSE(BlockStackEnv::Create(negative).ok());
}

TEST(BlockStackEnvTest, TheRasterisedLocalViewShowsTheBlocksAndTheTableAroundTheGripper) {
  BlockStackEnvOptions o;
  o.local_view_cells = 8;
  o.local_view_cell = 0.05;  // a 0.4 m window: cells [-0.2, -0.15), ..., [0.15, 0.2) around it
  auto env = MakeEnv(o);
  const ObsSpec& spec = env->observation_spec();
  const ObsPart* part = spec.Find("local_view");
  ASSERT_NE(part, nullptr);
  ASSERT_EQ(part->size, 64);
  EXPECT_EQ(part->offset, 41 + 8);  // after "nearby_blocks"
  std::vector<float> obs(spec.dim);
  env->Reset(0, obs);
  // Gripper at (0, 0.3): the window spans z in [0.1, 0.5], above the blocks: empty.
  auto cell = [&](int row, int col) { return obs[part->offset + row * 8 + col]; };
  for (int j = 0; j < 64; ++j) EXPECT_EQ(obs[part->offset + j], 0.0f) << j;
  // Lower the gripper to (0.0125, 0.1): z in [-0.1, 0.3]; rows 0-1 are under the table.
  // Block 5 (y [-0.025, 0.025], z [0, 0.05]) covers row 2 (z [0, 0.05]) in columns 3
  // (y [-0.0375, 0.0125)) and 4 ([0.0125, 0.0625)): 0.0375 and 0.0125 of their 0.05 width.
  env->PlaceGripper(0.0125, 0.1, 0.094);
  env->WriteObservation(obs);
  for (int col = 0; col < 8; ++col) {
    EXPECT_FLOAT_EQ(cell(0, col), 1.0f) << "table, column " << col;
    EXPECT_FLOAT_EQ(cell(1, col), 1.0f) << "table, column " << col;
    EXPECT_EQ(cell(3, col), 0.0f) << "above the blocks, column " << col;
  }
  EXPECT_NEAR(cell(2, 3), 0.0375f / 0.05f, 1e-5);
  EXPECT_NEAR(cell(2, 4), 0.0125f / 0.05f, 1e-5);
  EXPECT_EQ(cell(2, 2), 0.0f);                     // y [-0.0875, -0.0375): between blocks 4 and 5
  EXPECT_NEAR(cell(2, 1), 0.0425f / 0.05f, 1e-5);  // block 4 (y [-0.145, -0.095])
  EXPECT_NEAR(cell(2, 0), 0.0075f / 0.05f, 1e-5);
  // A block held at the gripper shows at the window's centre, whatever the number of blocks:
  // the same view in a 5-block scene with that block placed alike.
  env->PlaceBlock(0, 0.0125, 0.2);
  env->WriteObservation(obs);
  // It spans y [-0.0125, 0.0375], z [0.175, 0.225]: a quarter of each of four cells.
  for (int row : {5, 6}) {
    for (int col : {3, 4}) EXPECT_NEAR(cell(row, col), 0.25f, 1e-5) << row << ", " << col;
  }
  EXPECT_EQ(cell(4, 3) + cell(7, 3) + cell(5, 2) + cell(5, 5), 0.0f);
  BlockStackEnvOptions five = o;
  five.num_blocks = 5;
  auto small = MakeEnv(five);
  std::vector<float> small_obs(small->observation_spec().dim);
  small->Reset(0, small_obs);
  small->PlaceGripper(0.0125, 0.1, 0.094);
  small->PlaceBlock(0, 0.0125, 0.2);
  for (int i = 1; i < 5; ++i) small->PlaceBlock(i, (i - 7) * 0.12, 0.025);  // far left
  env->PlaceBlock(0, 0.0125, 0.2);
  for (int i = 1; i < 11; ++i)
    env->PlaceBlock(i, i < 5 ? (i - 7) * 0.12 : 0.26 + (i - 5) * 0.08, 0.025);
  small->WriteObservation(small_obs);
  env->WriteObservation(obs);
  const ObsPart* small_part = small->observation_spec().Find("local_view");
  ASSERT_NE(small_part, nullptr);
  for (int j = 0; j < 64; ++j) {
    EXPECT_FLOAT_EQ(small_obs[small_part->offset + j], obs[part->offset + j]) << j;
  }
  BlockStackEnvOptions bad = o;
  bad.local_view_cells = 65;
  EXPECT_FALSE(BlockStackEnv::Create(bad).ok());
}

// Stacks blocks 0 and 1 onto block 5 (at y = 0 in the row): a tower of three.
void BuildTowerOfThree(BlockStackEnv& env) {
  env.PlaceGripper(0.5, 0.5, 0.094);
  env.PlaceBlock(0, 0.0, 0.075);
  env.PlaceBlock(1, 0.0, 0.125);
}

TEST(BlockStackEnvTest, ATowerOfBlocksThatWereNeverGraspedEarnsNothingAndScoresZero) {
  // A heap pushed (here: put) into place is no stacking: with require_grasp (default) only
  // blocks held between both fingers while lifted count, in the reward and in the score.
  auto env = MakeEnv();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  BuildTowerOfThree(*env);
  for (int t = 0; t < 50; ++t) {
    const StepResult r = env->Step(kHold, obs);
    ASSERT_FALSE(r.done);
    EXPECT_NEAR(r.reward, 0.0, 1e-6) << "step " << t;
  }
  EXPECT_EQ(env->stacked_blocks(), 0.0);
  EXPECT_EQ(env->episode_score(), 0.0);
  EXPECT_EQ(env->tower_state().stacked_blocks, 2);  // it does stand
  EXPECT_NEAR(env->tower_state().tower_height, 0.10, 0.002);
  EXPECT_NEAR(obs[10 + 3 * 1], 0.125f, 0.002f);  // the top block stays on the tower
}

TEST(BlockStackEnvTest, ATowerOfThreeEarnsFourPerLevelWithoutTheGraspRule) {
  BlockStackEnvOptions options;
  options.require_grasp = false;
  auto env = MakeEnv(options);
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  BuildTowerOfThree(*env);
  for (int t = 0; t < 50; ++t) env->Step(kHold, obs);
  EXPECT_NEAR(env->stacked_blocks(), 2.0, 0.04);  // two blocks above the base
  EXPECT_NEAR(env->max_stacked_blocks(), 2.0, 0.04);
}

TEST(BlockStackEnvTest, WithoutTheGraspRuleEachBlockAboveAnotherAddsTwo) {
  BlockStackEnvOptions options;
  options.require_grasp = false;
  auto env = MakeEnv(options);
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  BuildTowerOfThree(*env);
  const StepResult r = env->Step(kHold, obs);
  EXPECT_NEAR(r.reward, 4.0 * 2 + 2 * 2.0, 0.2);
  // A block on the table alone earns nothing, and a lone lifted block (in the air, no
  // block under it) earns the lift term but is no tower.
  env->Reset(0, obs);
  EXPECT_NEAR(env->Step(kHold, obs).reward, 0.0, 1e-3);
  env->PlaceBlock(0, 0.06, 0.3);
  const TowerState tower = env->tower_state();
  EXPECT_TRUE(tower.lifted[0]);
  EXPECT_FALSE(tower.supported[0]);
  EXPECT_EQ(tower.stacked_blocks, 0);
  EXPECT_NEAR(tower.tower_height, 0.0, 1e-3);
}

TEST(BlockStackEnvTest, TheRewardFlagsPartShowsTheStickyFlagsThatPositionsNoLongerShow) {
  BlockStackEnvOptions options;
  options.require_grasp = false;  // every block is eligible for the lift terms
  options.reward_flags = true;
  options.time_left = true;
  auto env = MakeEnv(options);
  const ObsSpec& spec = env->observation_spec();
  const ObsPart* flags = spec.Find("reward_flags");
  ASSERT_NE(flags, nullptr);
  EXPECT_EQ(flags->size, 3 * 11);
  EXPECT_EQ(flags->offset + flags->size, spec.Find("time_left")->offset);  // time_left last
  EXPECT_EQ(MakeEnv()->observation_spec().Find("reward_flags"), nullptr);  // off by default
  std::vector<float> obs(spec.dim);
  env->Reset(0, obs);
  for (int i = 0; i < 33; ++i) EXPECT_EQ(obs[flags->offset + i], 0.0f) << i;
  BuildTowerOfThree(*env);  // blocks 0 and 1 on top of each other at y = 0
  env->Step(kHold, obs);
  auto flag = [&](int block, int k) { return obs[flags->offset + 3 * block + k]; };
  for (int b : {0, 1}) {
    EXPECT_EQ(flag(b, 0), 0.0f) << "block " << b << " was never held";
    EXPECT_EQ(flag(b, 1), 1.0f) << "block " << b << " lifted";
    EXPECT_EQ(flag(b, 2), 1.0f) << "block " << b << " above another";
  }
  EXPECT_EQ(flag(5, 1), 0.0f);  // the base stays on the table
  // Put both back on the table: the positions show no tower, the sticky flags still pay 2
  // each, and the part still shows them.
  env->PlaceBlock(0, -0.66, 0.025);
  env->PlaceBlock(1, 0.66, 0.025);
  const StepResult r = env->Step(kHold, obs);
  EXPECT_NEAR(r.reward, 2 * 2.0, 1e-3);
  for (int b : {0, 1}) EXPECT_EQ(flag(b, 2), 1.0f) << "block " << b;
}

TEST(BlockStackEnvTest, TheTowerTopPartPointsAtTheHighestSupportedStackWhereverTheGripperIs) {
  BlockStackEnvOptions options;
  options.tower_top = true;
  options.reward_flags = true;
  auto env = MakeEnv(options);
  const ObsSpec& spec = env->observation_spec();
  const ObsPart* top = spec.Find("tower_top");
  ASSERT_NE(top, nullptr);
  EXPECT_EQ(top->size, 3);
  EXPECT_EQ(top->offset, spec.Find("nearby_blocks")->offset + spec.Find("nearby_blocks")->size);
  EXPECT_EQ(top->offset + top->size, spec.Find("reward_flags")->offset);
  EXPECT_EQ(MakeEnv()->observation_spec().Find("tower_top"), nullptr);  // off by default
  std::vector<float> obs(spec.dim);
  const ObsPart* gripper = spec.Find("gripper_position");
  auto expect_top = [&](double y, double z, float height, const char* what) {
    const float gy = obs[gripper->offset + 1], gz = obs[gripper->offset + 2];
    EXPECT_NEAR(obs[top->offset], y - gy, 2e-3) << what;
    EXPECT_NEAR(obs[top->offset + 1], z - gz, 2e-3) << what;
    EXPECT_EQ(obs[top->offset + 2], height) << what;
  };
  // Every block on the table: they tie, and the one nearest the gripper (above y = 0) wins.
  env->Reset(0, obs);
  expect_top(0.0, 0.025, 1.0f, "the row at the start");
  // Blocks 0 and 1 on block 5 (y = 0): the top is block 1, three blocks high, also seen from
  // the far end of the row, where four other blocks are nearer than the tower.
  BuildTowerOfThree(*env);
  env->Step(kHold, obs);
  expect_top(0.0, 0.125, 3.0f, "the tower, from y = 0.5");
  env->PlaceGripper(-0.55, 0.3, 0.094);
  env->Step(kHold, obs);
  expect_top(0.0, 0.125, 3.0f, "the tower, from y = -0.55");
  // A block in the air is higher but supported by nothing: not the tower's top.
  env->PlaceBlock(2, 0.3, 0.35);
  env->Step(kHold, obs);
  expect_top(0.0, 0.125, 3.0f, "with a block falling");
}

TEST(BlockStackEnvTest, SameSeedAndActionsGiveTheSameObservations) {
  BlockStackEnvOptions options;
  options.placement = BlockPlacement::kRandom;
  options.num_blocks = 5;
  options.episode_length = 300;
  auto a = MakeEnv(options), b = MakeEnv(options);
  const int dim = a->observation_spec().dim;  // 8 + 15 + the 8-float local view
  std::vector<float> obs_a(dim), obs_b(dim), obs_c(dim);
  a->Reset(7, obs_a);
  b->Reset(7, obs_b);
  EXPECT_EQ(obs_a, obs_b);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int t = 0; t < 300; ++t) {
    const float action[3] = {u(rng), u(rng), u(rng)};
    const StepResult ra = a->Step(action, obs_a);
    const StepResult rb = b->Step(action, obs_b);
    ASSERT_EQ(obs_a, obs_b) << "step " << t;
    ASSERT_EQ(ra.reward, rb.reward);
    ASSERT_EQ(ra.done, rb.done);
    if (ra.done) break;
  }
  b->Reset(8, obs_c);
  a->Reset(7, obs_a);
  EXPECT_NE(obs_a, obs_c) << "another seed places the blocks elsewhere";
}

TEST(BlockStackEnvTest, TheTimeLeftPartCountsDownFromOneToZeroAndIsOffByDefault) {
  EXPECT_EQ(MakeEnv()->observation_spec().Find("time_left"), nullptr);
  BlockStackEnvOptions options;
  options.episode_length = 8;
  options.local_view_cells = 4;
  options.time_left = true;
  auto env = MakeEnv(options);
  const ObsSpec& spec = env->observation_spec();
  const ObsPart* part = spec.Find("time_left");
  ASSERT_NE(part, nullptr);
  EXPECT_EQ(part->size, 1);
  EXPECT_EQ(part->offset, spec.dim - 1);  // last, after the local view
  EXPECT_EQ(spec.dim, 41 + 8 + 16 + 1);
  std::vector<float> obs(spec.dim);
  env->Reset(3, obs);
  EXPECT_FLOAT_EQ(obs[part->offset], 1.0f);
  StepResult r;
  for (int t = 1; t <= 8; ++t) {
    r = env->Step(kHold, obs);
    EXPECT_FLOAT_EQ(obs[part->offset], (8 - t) / 8.0f) << "after step " << t;
  }
  EXPECT_TRUE(r.done);
  EXPECT_TRUE(r.info.truncated);
  // The other parts are where they are without it.
  options.time_left = false;
  auto plain = MakeEnv(options);
  std::vector<float> plain_obs(plain->observation_spec().dim);
  plain->Reset(3, plain_obs);
  env->Reset(3, obs);
  ASSERT_EQ(plain_obs.size() + 1, obs.size());
  for (size_t i = 0; i < plain_obs.size(); ++i) EXPECT_EQ(plain_obs[i], obs[i]) << i;
}

TEST(BlockStackEnvTest, LongRandomActionRolloutsStayFiniteAndEndAtTheTimeLimit) {
  auto env = MakeEnv();  // 11 blocks, 1000-step episodes
  std::vector<float> obs(env->observation_spec().dim);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int episode = 0; episode < 4; ++episode) {
    env->Reset(episode, obs);
    // Episodes 0 and 1: uniform actions; 2 and 3: bang-bang (the harshest inputs).
    const bool bang = episode >= 2;
    StepResult r;
    int t = 0;
    do {
      float action[3];
      for (float& a : action) a = bang ? (u(rng) < 0 ? -1.0f : 1.0f) : u(rng);
      r = env->Step(action, obs);
      ++t;
      for (float v : obs) ASSERT_TRUE(std::isfinite(v)) << "episode " << episode << " step " << t;
      ASSERT_TRUE(std::isfinite(r.reward));
    } while (!r.done);
    EXPECT_FALSE(env->physics_failed()) << "episode " << episode;
    EXPECT_FALSE(env->block_left_workspace()) << "episode " << episode;
    EXPECT_EQ(t, 1000);
    EXPECT_TRUE(r.info.truncated);
    for (int i = 0; i < 11; ++i) {
      EXPECT_LT(std::abs(env->block(i).y), 0.8 + 0.03) << "walls hold block " << i;
      EXPECT_GT(env->block(i).z, 0.0);
    }
  }
}

TEST(BlockStackEnvTest, APhysicsFailureEndsTheEpisodeWithThePenalty) {
  BlockStackEnvOptions options;
  options.failure_penalty = -7.0;
  auto env = MakeEnv(options);
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  // MuJoCo reports the instability through its global warning hook, which by default
  // prints and appends to MUJOCO_LOG.TXT in the working directory; silence it here.
  void (*previous)(const char*) = mju_user_warning;
  mju_user_warning = [](const char*) {};
  env->PlaceBlock(2, std::numeric_limits<double>::quiet_NaN(), 0.025);
  const StepResult r = env->Step(kHold, obs);
  mju_user_warning = previous;
  EXPECT_TRUE(r.done);
  EXPECT_FALSE(r.info.truncated);
  EXPECT_TRUE(env->physics_failed());
  EXPECT_EQ(r.reward, -7.0f);
  env->Reset(1, obs);  // a reset recovers
  EXPECT_FALSE(env->Step(kHold, obs).done);
}

TEST(BlockStackEnvTest, ABlockOutsideTheWorkspaceEndsTheEpisode) {
  auto env = MakeEnv();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  env->PlaceBlock(4, 2.0, 0.025);  // beyond the right wall
  const StepResult r = env->Step(kHold, obs);
  EXPECT_TRUE(r.done);
  EXPECT_TRUE(env->block_left_workspace());
  EXPECT_FALSE(r.info.truncated);
}

TEST(BlockStackEnvTest, GripperStaysAboveTheTableAndBetweenTheWalls) {
  auto env = MakeEnv();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  const float down_right[3] = {1.0f, -1.0f, 1.0f};
  for (int t = 0; t < 200; ++t) env->Step(down_right, obs);
  EXPECT_GE(env->gripper_z(), kGripperMinZ - 0.005);
  EXPECT_LT(env->gripper_y(), 0.8 - 0.05);
}

TEST(BlockStackEnvTest, RejectsInvalidOptionsNamingTheField) {
  BlockStackEnvOptions options;
  options.frame_skip = 0;
  auto env = BlockStackEnv::Create(options);
  ASSERT_FALSE(env.ok());
  EXPECT_NE(env.status().message().find("frame_skip"), std::string::npos);
  options = {};
  options.row_spacing = 0.2;  // 11 blocks x 0.2 m do not fit between the walls
  EXPECT_FALSE(BlockStackEnv::Create(options).ok());
  options = {};
  options.num_blocks = 5;
  EXPECT_FALSE(BlockStackEnv::Create(options, BlockStackEnv::ModelFor(11)).ok())
      << "a model with another block count is refused";
}

TEST(BlockStackEnvTest, ConfigRoundTripsThroughTheOptions) {
  BlockStackEnvOptions options;
  options.num_blocks = 5;
  options.placement = BlockPlacement::kRandom;
  options.require_grasp = false;
  options.failure_penalty = -3.0;
  options.time_left = true;
  options.reward_flags = true;
  options.tower_top = true;
  auto back = BlockStackEnvOptionsFromConfig(BlockStackEnvConfigFromOptions(options));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->num_blocks, 5);
  EXPECT_EQ(back->placement, BlockPlacement::kRandom);
  EXPECT_FALSE(back->require_grasp);
  EXPECT_EQ(back->failure_penalty, -3.0);
  EXPECT_TRUE(back->time_left);
  EXPECT_TRUE(back->reward_flags);
  EXPECT_TRUE(back->tower_top);
  auto defaults = BlockStackEnvOptionsFromConfig(proto::BlockStackEnvConfig());
  ASSERT_TRUE(defaults.ok());
  EXPECT_EQ(defaults->num_blocks, 11);
  EXPECT_EQ(defaults->episode_length, 1000);
  EXPECT_TRUE(defaults->require_grasp);
  EXPECT_FALSE(defaults->time_left);
  EXPECT_FALSE(defaults->tower_top);
  proto::BlockStackEnvConfig bad;
  bad.set_num_blocks(100);
  EXPECT_FALSE(BlockStackEnvOptionsFromConfig(bad).ok());
}

TEST(BlockStackEnvTest, ACopiedSceneContinuesExactlyAsTheOriginalAndLeavesItUntouched) {
  BlockStackEnvOptions options;
  options.num_blocks = 5;
  options.episode_length = 200;
  options.placement = BlockPlacement::kRandom;
  options.placement_half_width = 0.3;
  auto original = MakeEnv(options), reference = MakeEnv(options), copy = MakeEnv(options);
  const int dim = original->observation_spec().dim;
  std::vector<float> obs_a(dim), obs_r(dim), obs_c(dim);
  original->Reset(7, obs_a);
  reference->Reset(7, obs_r);
  copy->Reset(99, obs_c);  // another scene, overwritten below
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  auto random_action = [&] { return std::vector<float>{uniform(rng), uniform(rng), uniform(rng)}; };
  for (int t = 0; t < 60; ++t) {
    const std::vector<float> a = random_action();
    original->Step(a, obs_a);
    reference->Step(a, obs_r);
  }
  ASSERT_TRUE(copy->CopyStateFrom(*original).ok());
  std::vector<std::vector<float>> actions;
  for (int t = 0; t < 80; ++t) actions.push_back(random_action());
  // The copy and the original, given the same actions, agree bit for bit.
  std::vector<float> rewards_copy;
  for (const std::vector<float>& a : actions) rewards_copy.push_back(copy->Step(a, obs_c).reward);
  // The copy's steps did not move the original: it still matches the untouched reference.
  for (size_t t = 0; t < actions.size(); ++t) {
    const float r = original->Step(actions[t], obs_a).reward;
    ASSERT_EQ(r, reference->Step(actions[t], obs_r).reward) << "step " << t;
    ASSERT_EQ(r, rewards_copy[t]) << "step " << t;
  }
  EXPECT_EQ(obs_a, obs_r);
  EXPECT_EQ(obs_a, obs_c);
  EXPECT_EQ(copy->step_count(), original->step_count());
  EXPECT_EQ(copy->stacked_blocks(), original->stacked_blocks());

  BlockStackEnvOptions other = options;
  other.num_blocks = 6;
  auto six = MakeEnv(other);
  const Status refused = six->CopyStateFrom(*original);
  EXPECT_EQ(refused.code(), StatusCode::kInvalidArgument) << refused.ToString();
  EXPECT_NE(refused.message().find("another model or options"), std::string::npos);
}

}  // namespace
}  // namespace spirl::envs
