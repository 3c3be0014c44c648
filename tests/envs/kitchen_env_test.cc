// KitchenEnv: observation layout, each subtask's goal on hand-set joint states, reward once
// per subtask (ordered and unordered), the episode-ending rules, determinism, long random
// rollouts, and the config conversion.
#include "envs/kitchen/kitchen_env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "env_spec/kitchen/kitchen_env_config.h"

namespace spirl::envs {
namespace {

using kitchen::Subtask;

std::unique_ptr<KitchenEnv> MakeKitchen(KitchenEnvOptions options = {}) {
  auto env = KitchenEnv::Create(options);
  EXPECT_TRUE(env.ok()) << env.status().ToString();
  return std::move(env).value();
}

const float kHold[4] = {0.0f, 0.0f, 0.0f, -1.0f};  // stay put, fingers open

TEST(KitchenEnvTest, ObservationHasNamedPartsOf31DimensionsAndFollowsTheState) {
  auto env = MakeKitchen();
  const ObsSpec& spec = env->observation_spec();
  ASSERT_EQ(spec.dim, 31);
  EXPECT_EQ(spec.ToString(),
            "ee_position:3,ee_velocity:3,finger_opening:1,finger_velocity:1,microwave:2,"
            "kettle:13,burner_knob:2,light_switch:2,completed:4");
  EXPECT_EQ(env->action_spec().dim, 4);
  std::vector<float> obs(spec.dim);
  env->Reset(3, obs);
  EXPECT_NEAR(obs[0], kKitchenEeStartX, 0.03 + 1e-6);
  EXPECT_NEAR(obs[1], kKitchenEeStartY, 0.03 + 1e-6);
  EXPECT_FLOAT_EQ(obs[2], kKitchenEeStartZ);
  EXPECT_NEAR(obs[6], kitchen::kFingerInnerGap + 2 * kitchen::kFingerTravel, 1e-6);
  EXPECT_NEAR(obs[10], kitchen::kKettleStartX, 0.01 + 1e-6);
  EXPECT_NEAR(obs[11], kitchen::kKettleStartY, 0.01 + 1e-6);
  EXPECT_NEAR(obs[12], kitchen::kKettleRestZ, 1e-6);
  EXPECT_NEAR(obs[13], 1.0f, 1e-6);  // upright: quaternion w = 1
  for (int i = 27; i < 31; ++i) EXPECT_EQ(obs[i], 0.0f) << "completion flag " << i - 27;

  env->SetDoorAngle(0.4);
  env->PlaceKettle(0.1, 0.05);
  env->SetKnobAngle(0.3);
  env->SetSwitchPosition(0.02);
  env->PlaceEndEffector(-0.1, 0.2, 0.25, 0.03);
  env->WriteObservation(obs);
  EXPECT_FLOAT_EQ(obs[0], -0.1f);
  EXPECT_FLOAT_EQ(obs[1], 0.2f);
  EXPECT_FLOAT_EQ(obs[2], 0.25f);
  EXPECT_NEAR(obs[6], 0.03f, 1e-6);
  EXPECT_FLOAT_EQ(obs[8], 0.4f);
  EXPECT_FLOAT_EQ(obs[10], 0.1f);
  EXPECT_FLOAT_EQ(obs[11], 0.05f);
  EXPECT_FLOAT_EQ(obs[23], 0.3f);
  EXPECT_FLOAT_EQ(obs[25], 0.02f);

  KitchenEnvOptions no_flags;
  no_flags.observe_completion = false;
  EXPECT_EQ(MakeKitchen(no_flags)->observation_spec().dim, 27);
}

TEST(KitchenEnvTest, EachSubtaskGoalHoldsExactlyBeyondItsTolerance) {
  const kitchen::SubtaskGoals goals;
  kitchen::ObjectState s;
  s.kettle_x = kitchen::kKettleStartX;
  s.kettle_y = kitchen::kKettleStartY;
  s.kettle_z = kitchen::kKettleRestZ;
  for (Subtask t : kitchen::kAllSubtasks)
    EXPECT_FALSE(kitchen::SubtaskAtGoal(t, s, goals)) << kitchen::SubtaskName(t);
  s.door_angle = 0.59;
  EXPECT_FALSE(kitchen::SubtaskAtGoal(Subtask::kMicrowave, s, goals));
  s.door_angle = 0.61;
  EXPECT_TRUE(kitchen::SubtaskAtGoal(Subtask::kMicrowave, s, goals));
  s.knob_angle = 0.69;
  EXPECT_FALSE(kitchen::SubtaskAtGoal(Subtask::kBurnerKnob, s, goals));
  s.knob_angle = 0.71;
  EXPECT_TRUE(kitchen::SubtaskAtGoal(Subtask::kBurnerKnob, s, goals));
  s.switch_position = 0.049;
  EXPECT_FALSE(kitchen::SubtaskAtGoal(Subtask::kLightSwitch, s, goals));
  s.switch_position = 0.051;
  EXPECT_TRUE(kitchen::SubtaskAtGoal(Subtask::kLightSwitch, s, goals));
  s.kettle_x = kitchen::kBurnerX + 0.03;
  s.kettle_y = kitchen::kBurnerY - 0.02;  // 3.6 cm off
  EXPECT_TRUE(kitchen::SubtaskAtGoal(Subtask::kKettle, s, goals));
  s.kettle_y = kitchen::kBurnerY - 0.03;  // 4.2 cm off
  EXPECT_FALSE(kitchen::SubtaskAtGoal(Subtask::kKettle, s, goals));
  s.kettle_y = kitchen::kBurnerY;
  s.kettle_z = kitchen::kKettleRestZ + 0.02;  // held above the burner
  EXPECT_FALSE(kitchen::SubtaskAtGoal(Subtask::kKettle, s, goals));
  s.kettle_z = kitchen::kKettleRestZ;
  s.kettle_speed = 0.2;  // sliding across
  EXPECT_FALSE(kitchen::SubtaskAtGoal(Subtask::kKettle, s, goals));
  s.kettle_speed = 0.0;
  s.kettle_upright = 0.5;  // tipped over
  EXPECT_FALSE(kitchen::SubtaskAtGoal(Subtask::kKettle, s, goals));
  s.kettle_upright = 1.0;
  EXPECT_TRUE(kitchen::SubtaskAtGoal(Subtask::kKettle, s, goals));
}

TEST(KitchenEnvTest, HandSetJointStatesReachTheGoalsInTheSimulatedScene) {
  auto env = MakeKitchen();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  for (Subtask t : kitchen::kAllSubtasks) EXPECT_FALSE(env->AtGoal(t)) << kitchen::SubtaskName(t);
  env->SetDoorAngle(0.65);
  env->PlaceKettle(kitchen::kBurnerX + 0.02, kitchen::kBurnerY);
  env->SetKnobAngle(0.75);
  env->SetSwitchPosition(0.06);
  for (Subtask t : kitchen::kAllSubtasks) EXPECT_TRUE(env->AtGoal(t)) << kitchen::SubtaskName(t);

  // They stay there: holding still for a few steps changes nothing (the switch is the only
  // target here and stays off, so the episode goes on).
  KitchenEnvOptions switch_only;
  switch_only.tasks = {Subtask::kLightSwitch};
  auto held = MakeKitchen(switch_only);
  held->Reset(0, obs);
  held->SetDoorAngle(0.65);
  held->PlaceKettle(kitchen::kBurnerX + 0.02, kitchen::kBurnerY);
  held->SetKnobAngle(0.75);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(held->Step(kHold, obs).reward, 0.0f);
  EXPECT_TRUE(held->AtGoal(Subtask::kMicrowave));
  EXPECT_TRUE(held->AtGoal(Subtask::kKettle));
  EXPECT_TRUE(held->AtGoal(Subtask::kBurnerKnob));
  EXPECT_NEAR(held->door_angle(), 0.65, 1e-3);
  EXPECT_NEAR(held->knob_angle(), 0.75, 1e-3);
  EXPECT_NEAR(held->kettle(2), kitchen::kKettleRestZ, 2e-3);
  EXPECT_FALSE(held->done());
}

TEST(KitchenEnvTest, StrictOrderCountsThePrefixDoneInOrderAndEndsWhenBroken) {
  auto env = MakeKitchen();  // target task: microwave, kettle, knob, switch, strictly
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  env->SetDoorAngle(0.8);
  StepResult r = env->Step(kHold, obs);
  EXPECT_EQ(r.reward, 1.0f);
  env->PlaceKettle(kitchen::kBurnerX, kitchen::kBurnerY);
  r = env->Step(kHold, obs);
  EXPECT_EQ(r.reward, 1.0f);
  EXPECT_FALSE(r.done);
  EXPECT_FALSE(env->sequence_broken());
  env->SetSwitchPosition(0.07);  // before the knob: the sequence is broken
  r = env->Step(kHold, obs);
  EXPECT_EQ(r.reward, 0.0f);
  EXPECT_TRUE(env->sequence_broken());
  EXPECT_TRUE(r.done) << "nothing more can be earned";
  EXPECT_FALSE(r.info.truncated);
  EXPECT_FALSE(r.info.success);
  EXPECT_EQ(env->subtasks_completed(), 2);
  EXPECT_EQ(obs[30], 1.0f) << "the switch is completed in the observation, though unrewarded";

  // Without end_when_done the episode goes on and earns nothing more.
  KitchenEnvOptions go_on;
  go_on.end_when_done = false;
  auto env2 = MakeKitchen(go_on);
  env2->Reset(0, obs);
  env2->SetKnobAngle(1.0);  // out of turn at once
  r = env2->Step(kHold, obs);
  EXPECT_EQ(r.reward, 0.0f);
  EXPECT_FALSE(r.done);
  env2->SetDoorAngle(0.8);
  env2->PlaceKettle(kitchen::kBurnerX, kitchen::kBurnerY);
  env2->SetSwitchPosition(0.07);
  for (int t = 0; t < 3; ++t) EXPECT_EQ(env2->Step(kHold, obs).reward, 0.0f);
  EXPECT_EQ(env2->subtasks_completed(), 0);

  // Two in one step in turn are both rewarded; a subtask outside `tasks` never breaks it.
  KitchenEnvOptions two;
  two.tasks = {Subtask::kMicrowave, Subtask::kKettle};
  auto env3 = MakeKitchen(two);
  env3->Reset(0, obs);
  env3->SetKnobAngle(1.0);
  EXPECT_EQ(env3->Step(kHold, obs).reward, 0.0f);
  EXPECT_FALSE(env3->sequence_broken());
  env3->SetDoorAngle(0.8);
  env3->PlaceKettle(kitchen::kBurnerX, kitchen::kBurnerY);
  r = env3->Step(kHold, obs);
  EXPECT_EQ(r.reward, 2.0f);
  EXPECT_TRUE(r.done);
  EXPECT_TRUE(r.info.success);
}

TEST(KitchenEnvTest, LenientOrderedRewardsCreditOnlyTheNextSubtaskAndEachOnce) {
  KitchenEnvOptions lenient;  // ordered microwave, kettle, knob, switch; early work kept
  lenient.strict_order = false;
  auto env = MakeKitchen(lenient);
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  env->SetKnobAngle(1.0);  // out of order: no reward yet
  StepResult r = env->Step(kHold, obs);
  EXPECT_EQ(r.reward, 0.0f);
  EXPECT_EQ(env->subtasks_completed(), 0);
  // The observation's "completed" flags tell what has been at its goal, rewarded or not, as
  // in the data (which rewards any order): the knob is done, the microwave not yet.
  EXPECT_EQ(obs[29], 1.0f);
  EXPECT_EQ(obs[27], 0.0f);
  env->SetDoorAngle(0.8);
  r = env->Step(kHold, obs);
  EXPECT_EQ(r.reward, 1.0f);  // microwave; the kettle is next and not done
  EXPECT_EQ(obs[27], 1.0f);
  EXPECT_EQ(obs[28], 0.0f);
  EXPECT_EQ(obs[29], 1.0f);
  r = env->Step(kHold, obs);
  EXPECT_EQ(r.reward, 0.0f) << "a subtask is rewarded once";
  env->SetDoorAngle(0.0);  // closing and reopening earns nothing again
  env->Step(kHold, obs);
  env->SetDoorAngle(0.8);
  EXPECT_EQ(env->Step(kHold, obs).reward, 0.0f);
  env->PlaceKettle(kitchen::kBurnerX, kitchen::kBurnerY);
  r = env->Step(kHold, obs);
  EXPECT_EQ(r.reward, 2.0f);  // the kettle, then the knob already at its goal
  EXPECT_EQ(env->subtasks_completed(), 3);
  EXPECT_FALSE(r.done);
  env->SetSwitchPosition(0.07);
  r = env->Step(kHold, obs);
  EXPECT_EQ(r.reward, 1.0f);
  EXPECT_TRUE(r.done) << "all four done ends the episode";
  EXPECT_TRUE(r.info.success);
  EXPECT_FALSE(r.info.truncated);
  EXPECT_EQ(env->subtasks_completed(), 4);

  KitchenEnvOptions go_on;
  go_on.end_when_done = false;
  go_on.tasks = {Subtask::kLightSwitch};
  auto data_env = MakeKitchen(go_on);
  data_env->Reset(0, obs);
  data_env->SetSwitchPosition(0.07);
  r = data_env->Step(kHold, obs);
  EXPECT_EQ(r.reward, 1.0f);
  EXPECT_TRUE(r.info.success);
  EXPECT_FALSE(r.done) << "without end_when_done the episode goes on";
}

TEST(KitchenEnvTest, UnorderedRewardsCreditAnyTargetOnceAndIgnoreOtherSubtasks) {
  KitchenEnvOptions options;
  options.ordered_rewards = false;
  options.tasks = {Subtask::kBurnerKnob, Subtask::kMicrowave};
  auto env = MakeKitchen(options);
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  env->SetSwitchPosition(0.07);  // not a target
  EXPECT_EQ(env->Step(kHold, obs).reward, 0.0f);
  EXPECT_EQ(obs[30], 1.0f) << "at its goal, so completed in the observation, though unrewarded";
  env->SetDoorAngle(0.8);
  EXPECT_EQ(env->Step(kHold, obs).reward, 1.0f);
  EXPECT_EQ(env->Step(kHold, obs).reward, 0.0f);
  env->SetKnobAngle(1.0);
  const StepResult r = env->Step(kHold, obs);
  EXPECT_EQ(r.reward, 1.0f);
  EXPECT_TRUE(r.done);
  EXPECT_EQ(env->subtasks_completed(), 2);
  EXPECT_FALSE(env->rewarded(Subtask::kLightSwitch));
}

TEST(KitchenEnvTest, EpisodesEndTruncatedAfterEpisodeLengthSteps) {
  auto env = MakeKitchen();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(1, obs);
  StepResult r;
  for (int t = 0; t < 280; ++t) {
    ASSERT_FALSE(env->done()) << "ended early at step " << t;
    r = env->Step(kHold, obs);
  }
  EXPECT_TRUE(r.done);
  EXPECT_TRUE(r.info.truncated);
  EXPECT_FALSE(r.info.success);
  EXPECT_EQ(r.info.step, 280);
}

TEST(KitchenEnvTest, AKettleOutOfTheWorkspaceEndsTheEpisode) {
  auto env = MakeKitchen();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  env->PlaceKettle(0.0, 0.0, 0.95);
  const StepResult r = env->Step(kHold, obs);
  EXPECT_TRUE(r.done);
  EXPECT_TRUE(env->kettle_left_workspace());
  EXPECT_FALSE(r.info.truncated);
}

TEST(KitchenEnvTest, APhysicsFailureEndsTheEpisodeWithThePenalty) {
  auto env = MakeKitchen();
  std::vector<float> obs(env->observation_spec().dim);
  env->Reset(0, obs);
  // MuJoCo reports the instability through its global warning hook, which by default
  // prints and appends to MUJOCO_LOG.TXT in the working directory; silence it here.
  void (*previous)(const char*) = mju_user_warning;
  mju_user_warning = [](const char*) {};
  env->PlaceKettle(std::numeric_limits<double>::quiet_NaN(), 0.0);
  const StepResult r = env->Step(kHold, obs);
  mju_user_warning = previous;
  EXPECT_TRUE(r.done);
  EXPECT_TRUE(env->physics_failed());
  EXPECT_EQ(r.reward, -1.0f);
  EXPECT_FALSE(r.info.truncated);
  env->Reset(1, obs);  // a reset recovers
  EXPECT_FALSE(env->Step(kHold, obs).done);
  EXPECT_FALSE(env->physics_failed());
}

TEST(KitchenEnvTest, TheSameSeedAndActionsGiveTheSameEpisode) {
  auto a = MakeKitchen(), b = MakeKitchen();
  std::vector<float> oa(a->observation_spec().dim), ob(oa.size());
  a->Reset(11, oa);
  b->Reset(11, ob);
  EXPECT_EQ(oa, ob);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int t = 0; t < 40; ++t) {
    const float action[4] = {u(rng), u(rng), u(rng), u(rng)};
    a->Step(action, oa);
    b->Step(action, ob);
  }
  EXPECT_EQ(oa, ob);
  b->Reset(12, ob);
  a->Reset(11, oa);
  EXPECT_NE(oa, ob) << "another seed starts elsewhere";
}

TEST(KitchenEnvTest, LongRandomRolloutsStayFiniteAndHealthy) {
  auto env = MakeKitchen();
  std::vector<float> obs(env->observation_spec().dim);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int steps = 0;
  for (int episode = 0; episode < 12; ++episode) {
    env->Reset(static_cast<uint64_t>(episode), obs);
    // Random actions held for a few steps, so the end effector travels and hits things.
    float action[4] = {0, 0, 0, 0};
    while (!env->done()) {
      if (steps % 5 == 0)
        for (float& a : action) a = u(rng);
      env->Step(action, obs);
      ++steps;
      for (size_t i = 0; i < obs.size(); ++i)
        ASSERT_TRUE(std::isfinite(obs[i])) << "obs " << i << " at step " << steps;
    }
    EXPECT_FALSE(env->physics_failed()) << "episode " << episode;
    EXPECT_FALSE(env->kettle_left_workspace()) << "episode " << episode;
  }
  EXPECT_GE(steps, 12 * 200);
}

TEST(KitchenEnvTest, BadOptionsAreRefusedNamingTheField) {
  KitchenEnvOptions o;
  o.tasks = {Subtask::kKettle, Subtask::kKettle};
  auto twice = KitchenEnv::Create(o);
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("twice"), std::string::npos);
  o = {};
  o.tasks.clear();
  EXPECT_FALSE(KitchenEnv::Create(o).ok());
  o = {};
  o.frame_skip = 0;
  EXPECT_NE(KitchenEnv::Create(o).status().message().find("frame_skip"), std::string::npos);
  o = {};
  o.goals.switch_travel = 0.2;
  EXPECT_NE(KitchenEnv::Create(o).status().message().find("switch_travel"), std::string::npos);
}

TEST(KitchenEnvTest, ConfigDefaultsAreTheTargetTaskAndRoundTrip) {
  auto defaults = KitchenEnvOptionsFromConfig(proto::KitchenEnvConfig());
  ASSERT_TRUE(defaults.ok()) << defaults.status().ToString();
  EXPECT_EQ(defaults->tasks.size(), 4u);
  EXPECT_TRUE(defaults->ordered_rewards);
  EXPECT_TRUE(defaults->strict_order);
  EXPECT_EQ(defaults->episode_length, 280);
  EXPECT_EQ(defaults->frame_skip, 40);
  proto::KitchenEnvConfig c;
  c.add_tasks("light_switch");
  c.add_tasks("microwave");
  c.set_ordered_rewards(false);
  c.set_strict_order(false);
  c.mutable_goals()->set_knob_angle(0.5);
  auto o = KitchenEnvOptionsFromConfig(c);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  ASSERT_EQ(o->tasks.size(), 2u);
  EXPECT_EQ(o->tasks[0], Subtask::kLightSwitch);
  EXPECT_FALSE(o->ordered_rewards);
  EXPECT_DOUBLE_EQ(o->goals.knob_angle, 0.5);
  auto again = KitchenEnvOptionsFromConfig(KitchenEnvConfigFromOptions(*o));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->tasks, o->tasks);
  EXPECT_EQ(again->ordered_rewards, o->ordered_rewards);
  EXPECT_FALSE(again->strict_order);
  EXPECT_DOUBLE_EQ(again->goals.knob_angle, 0.5);
  c.add_tasks("toaster");
  auto bad = KitchenEnvOptionsFromConfig(c);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("toaster"), std::string::npos);
  EXPECT_NE(bad.status().ToString().find("tasks"), std::string::npos);
}

}  // namespace
}  // namespace spirl::envs
