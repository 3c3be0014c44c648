// ActorDaemon and Evaluator end to end against the fake replay and learner, with a saved
// random-initialised skill model and the real demo maze (and a small block-stacking task).

#include "actor/service/actor_daemon.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "actor/service/evaluator.h"
#include "actor/service/policy_snapshot.h"
#include "common/config/config_errors.h"
#include "common/config/service_config.h"
#include "common/io/temp_dir.h"
#include "common/model/skill_model_config.h"
#include "common/model/skill_model_io.h"
#include "env_spec/maze_env_config.h"
#include "envs/env_factory.h"
#include "tests/actor/service/fakes.h"

namespace spirl::actor {
namespace {

using fakes::FakeLearner;
using fakes::FakeReplay;
using std::chrono::milliseconds;

// A run directory with a small random skill model and a service config pointing at the fakes.
struct RunFixture {
  io::TempDirectory dir = io::TempDirectory::Create("spirl_actor_daemon_").value();
  proto::ServiceConfig config;
  RunFixture(const FakeReplay& replay, const FakeLearner& learner) {
    proto::SkillModelSpec spec;
    proto::SkillModelConfig* c = spec.mutable_model();
    c->set_hidden(32);
    c->set_prior_layers(3);
    config::ConfigErrors errors;
    model::ResolveSkillModelConfig(c, "maze", errors);
    spec.set_domain("maze");
    spec.set_action_dim(2);
    spec.set_prior_input_dim(18);
    nn::Rng rng(1);
    model::SkillModel skill(*c, model::DimsOf(spec), &rng);
    std::filesystem::create_directories(dir.File("skill"));
    EXPECT_TRUE(model::SaveSkillModel(dir.File("skill"), spec, &skill).ok());
    proto::TrainConfig* t = config.mutable_train();
    t->set_skill_model(dir.File("skill"));
    t->mutable_env()->set_layout("demo");
    t->mutable_env()->set_episode_length(30);
    t->mutable_run()->set_run_dir(dir.File("run"));
    t->mutable_run()->set_seed(3);
    t->set_eval_episodes(2);
    proto::ActorServiceConfig* a = config.mutable_actor();
    a->set_replay(replay.endpoint());
    a->set_params(learner.params());
    a->set_snapshot(learner.snapshot());
    a->set_envs(4);
    a->set_batch_transitions(5);
    a->set_eval_every_updates(500);
    EXPECT_TRUE(config::ValidateServiceConfig(&config).ok());
  }
};

// The learner's version-1 snapshot: a policy of the run's shape.
proto::ParameterSnapshot FirstSnapshot(const proto::ServiceConfig& config, uint64_t version,
                                       uint64_t updates) {
  auto env = envs::MakeMazeEnv(config.train().env()).value();
  model::ActorModels m =
      model::BuildActorModels(config.train(), env->observation_spec(), env->action_spec().dim)
          .value();
  proto::ParameterSnapshot s;
  s.set_version(version);
  s.set_updates(updates);
  s.set_env_steps(updates * 10);
  *s.mutable_policy() = PolicyTensors(m.policy.get()).value();
  return s;
}

TEST(ActorDaemonTest,
     StepsUntilMaxEnvStepsAndSendsConsecutiveBatchesLabelledWithTheSnapshotVersion) {
  FakeReplay replay;
  FakeLearner learner;
  RunFixture setup(replay, learner);
  learner.SetReplies({FirstSnapshot(setup.config, 1, 0)});
  auto daemon =
      ActorDaemon::Create({.config = setup.config, .index = 2, .max_env_steps = 400}).value();
  std::atomic<bool> stop{false};
  ASSERT_TRUE(daemon->Run(stop).ok());
  EXPECT_EQ(daemon->client_id(), "actor-2");
  EXPECT_GE(daemon->stats().env_steps, 400);
  const std::vector<proto::InsertBatch> batches = replay.batches();
  ASSERT_FALSE(batches.empty());
  uint64_t transitions = 0, steps = 0;
  for (size_t i = 0; i < batches.size(); ++i) {
    EXPECT_EQ(batches[i].sequence(), i + 1);
    EXPECT_EQ(batches[i].client_id(), "actor-2");
    EXPECT_LE(batches[i].count(), 5u);
    EXPECT_EQ(batches[i].obs_size(), static_cast<int>(batches[i].count() * 22));
    EXPECT_EQ(batches[i].action_size(), static_cast<int>(batches[i].count() * 10));
    for (uint64_t v : batches[i].policy_version()) EXPECT_EQ(v, 1u);
    for (uint32_t s : batches[i].env_steps()) steps += s;
    transitions += batches[i].count();
  }
  EXPECT_EQ(transitions, static_cast<uint64_t>(daemon->stats().transitions));
  EXPECT_LE(steps, static_cast<uint64_t>(daemon->stats().env_steps));
  const proto::Hello hello = replay.last_hello();
  EXPECT_EQ(hello.env().obs_dim(), 22u);
  EXPECT_EQ(hello.env().action_dim(), 10u);
  EXPECT_EQ(hello.env().horizon(), 10u);
  EXPECT_EQ(hello.config_fingerprint(), config::ConfigFingerprint(setup.config));
}

TEST(ActorDaemonTest, WithNStepTargetsEverySkillIsSentOnceAsAKStepTransitionWithItsDiscount) {
  FakeReplay replay;
  FakeLearner learner;
  RunFixture setup(replay, learner);
  setup.config.mutable_train()->set_n_step_targets(2);
  setup.config.mutable_train()->mutable_env()->set_episode_length(50);  // 5 skills an episode
  ASSERT_TRUE(config::ValidateServiceConfig(&setup.config).ok());
  const float gamma = setup.config.train().agent().gamma();
  learner.SetReplies({FirstSnapshot(setup.config, 1, 0)});
  auto daemon =
      ActorDaemon::Create({.config = setup.config, .index = 0, .max_env_steps = 600}).value();
  std::atomic<bool> stop{false};
  ASSERT_TRUE(daemon->Run(stop).ok());
  uint64_t transitions = 0;
  int two_step = 0, ended_inside = 0, ended_alone = 0;
  for (const proto::InsertBatch& b : replay.batches()) {
    ASSERT_EQ(b.discount_size(), static_cast<int>(b.count()));
    for (uint32_t i = 0; i < b.count(); ++i) {
      const float d = b.discount(static_cast<int>(i));
      const bool done = b.done(static_cast<int>(i)) != 0.0f;
      ASSERT_TRUE(d == gamma || d == gamma * gamma) << d;
      if (d == gamma * gamma && !done) ++two_step;
      if (d == gamma * gamma && done) ++ended_inside;  // the episode's last two skills
      if (d == gamma && done) ++ended_alone;           // its last skill
    }
    transitions += b.count();
  }
  EXPECT_EQ(transitions, static_cast<uint64_t>(daemon->stats().transitions));  // each once
  EXPECT_GT(two_step, 0);
  EXPECT_GT(ended_inside, 0);
  EXPECT_GE(ended_alone, ended_inside);  // an ended episode of >= 2 skills has one of each
}

TEST(ActorDaemonTest, RefusalByTheReplayEndsRunWithTheReason) {
  FakeReplay replay;
  FakeLearner learner;
  replay.Refuse("env spec differs from the replay's");
  RunFixture setup(replay, learner);
  auto daemon = ActorDaemon::Create({.config = setup.config, .max_env_steps = 100}).value();
  std::atomic<bool> stop{false};
  Status s = daemon->Run(stop);
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("env spec differs"), std::string::npos) << s.ToString();
}

TEST(ActorDaemonTest, StopsCleanlyWhileWaitingForTheFirstSnapshot) {
  FakeReplay replay;
  FakeLearner learner;  // serves no snapshot
  RunFixture setup(replay, learner);
  auto daemon = ActorDaemon::Create({.config = setup.config}).value();
  std::atomic<bool> stop{false};
  std::thread stopper([&] {
    replay.WaitUntil([&] { return replay.hellos_locked() > 0; });
    stop = true;
  });
  EXPECT_TRUE(daemon->Run(stop).ok());
  stopper.join();
  EXPECT_EQ(daemon->stats().env_steps, 0);
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(EvaluatorTest, EvaluatesDueSnapshotsAndWritesMetricsRowsAndASummary) {
  FakeReplay replay;
  FakeLearner learner;
  RunFixture setup(replay, learner);
  auto evaluator = Evaluator::Create({.config = setup.config}).value();
  // Version 1 (0 updates) is evaluated; version 2 (300 updates) is not due; version 3
  // (600 updates >= 0 + 500) is.
  for (auto [version, updates] : {std::pair<uint64_t, uint64_t>{1, 0}, {2, 300}, {3, 600}}) {
    auto row = evaluator->Consider(FirstSnapshot(setup.config, version, updates));
    ASSERT_TRUE(row.ok()) << row.status().ToString();
    EXPECT_EQ(row->has_value(), version != 2) << "version " << version;
    if (row->has_value()) {
      EXPECT_EQ((*row)->policy_version, version);
      EXPECT_EQ((*row)->env_steps, updates * 10);
    }
  }
  EXPECT_EQ(evaluator->evaluations(), 2u);
  const std::string csv = ReadAll(setup.dir.File("run/metrics.csv"));
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "env_steps,updates,success_rate,return,success_rate_stochastic,return_stochastic,"
            "policy_version,wall_s");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);
  const std::string summary = ReadAll(setup.dir.File("run/eval_summary.json"));
  EXPECT_NE(summary.find("\"best_success_rate\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"policy_version\": 3"), std::string::npos) << summary;
}

TEST(EvaluatorTest, SameRoundAndParametersGiveTheSameEvaluation) {
  FakeReplay replay;
  FakeLearner learner;
  RunFixture setup(replay, learner);
  auto evaluator = Evaluator::Create({.config = setup.config}).value();
  const envs::EpisodeSummary a = evaluator->Evaluate(false, 4), b = evaluator->Evaluate(false, 4);
  EXPECT_EQ(a.mean_return, b.mean_return);
  EXPECT_EQ(a.success_rate, b.success_rate);
}

TEST(EvaluatorTest, RunEvaluatesTheSnapshotServedOnConnect) {
  FakeReplay replay;
  FakeLearner learner;
  RunFixture setup(replay, learner);
  learner.SetReplies({FirstSnapshot(setup.config, 1, 0)});
  auto evaluator = Evaluator::Create({.config = setup.config, .max_evaluations = 1}).value();
  std::atomic<bool> stop{false};
  ASSERT_TRUE(evaluator->Run(stop).ok());
  EXPECT_EQ(evaluator->evaluations(), 1u);
}

// The same run on a 3-block stacking task (17-d observations, 3-d actions), with a random
// closed-loop skill model on the gripper's parts (as pretrain_block_stack.pbtxt).
struct BlockRunFixture {
  io::TempDirectory dir = io::TempDirectory::Create("spirl_actor_blocks_").value();
  proto::ServiceConfig config;
  BlockRunFixture(const FakeReplay& replay, const FakeLearner& learner) {
    proto::SkillModelSpec spec;
    proto::SkillModelConfig* c = spec.mutable_model();
    c->set_hidden(32);
    c->set_prior_layers(3);
    c->set_decoder(proto::SkillModelConfig::CLOSED_LOOP);
    c->set_closed_loop_layers(2);
    for (const char* part :
         {"gripper_position", "gripper_velocity", "gripper_angle", "finger_opening"}) {
      c->add_prior_obs_parts(part);
      c->add_decoder_obs_parts(part);
    }
    config::ConfigErrors errors;
    model::ResolveSkillModelConfig(c, "block_stack", errors);
    spec.set_domain("block_stack");
    spec.set_action_dim(3);
    spec.set_prior_input_dim(8);
    spec.set_decoder_state_dim(8);
    nn::Rng rng(1);
    model::SkillModel skill(*c, model::DimsOf(spec), &rng);
    std::filesystem::create_directories(dir.File("skill"));
    EXPECT_TRUE(model::SaveSkillModel(dir.File("skill"), spec, &skill).ok());
    proto::TrainConfig* t = config.mutable_train();
    t->set_skill_model(dir.File("skill"));
    t->mutable_block_stack()->set_num_blocks(3);
    t->mutable_block_stack()->set_episode_length(30);
    t->mutable_run()->set_run_dir(dir.File("run"));
    t->mutable_run()->set_seed(3);
    t->set_eval_episodes(2);
    proto::ActorServiceConfig* a = config.mutable_actor();
    a->set_replay(replay.endpoint());
    a->set_params(learner.params());
    a->set_snapshot(learner.snapshot());
    a->set_envs(2);
    a->set_batch_transitions(5);
    a->set_eval_every_updates(500);
    Status valid = config::ValidateServiceConfig(&config);
    EXPECT_TRUE(valid.ok()) << valid.ToString();
  }
};

proto::ParameterSnapshot BlockSnapshot(const proto::ServiceConfig& config, uint64_t version) {
  auto env = envs::MakeEnv(config.train()).value();
  model::ActorModels m =
      model::BuildActorModels(config.train(), env->observation_spec(), env->action_spec().dim)
          .value();
  proto::ParameterSnapshot s;
  s.set_version(version);
  *s.mutable_policy() = PolicyTensors(m.policy.get()).value();
  return s;
}

TEST(ActorDaemonTest, StepsABlockStackingTaskAndSendsItsObservationsWithTheBlockFingerprint) {
  FakeReplay replay;
  FakeLearner learner;
  BlockRunFixture setup(replay, learner);
  learner.SetReplies({BlockSnapshot(setup.config, 1)});
  auto daemon = ActorDaemon::Create({.config = setup.config, .max_env_steps = 100}).value();
  std::atomic<bool> stop{false};
  ASSERT_TRUE(daemon->Run(stop).ok());
  const std::vector<proto::InsertBatch> batches = replay.batches();
  ASSERT_FALSE(batches.empty());
  // 3 blocks: 8 gripper floats, 9 of "blocks", 6 of "nearby_blocks" (all 3 blocks).
  EXPECT_EQ(batches[0].obs_size(), static_cast<int>(batches[0].count() * 23));
  const proto::Hello hello = replay.last_hello();
  EXPECT_EQ(hello.env().obs_dim(), 23u);
  EXPECT_EQ(hello.env().action_dim(), 10u);
  EXPECT_EQ(hello.config_fingerprint(), config::ConfigFingerprint(setup.config));
  RunFixture maze(replay, learner);
  EXPECT_NE(hello.config_fingerprint(), config::ConfigFingerprint(maze.config));
}

TEST(EvaluatorTest, ABlockStackingRunLogsStackedBlocksInTheMetricsAndTheSummary) {
  FakeReplay replay;
  FakeLearner learner;
  BlockRunFixture setup(replay, learner);
  auto evaluator = Evaluator::Create({.config = setup.config}).value();
  auto row = evaluator->Consider(BlockSnapshot(setup.config, 1));
  ASSERT_TRUE(row.ok()) << row.status().ToString();
  ASSERT_TRUE(row->has_value());
  EXPECT_GE((*row)->deterministic.mean_score, 0.0);
  EXPECT_LE((*row)->deterministic.mean_score, 2.0);
  const std::string csv = ReadAll(setup.dir.File("run/metrics.csv"));
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "env_steps,updates,success_rate,return,success_rate_stochastic,return_stochastic,"
            "policy_version,wall_s,"
            "stacked_blocks,stacked_blocks_stochastic");
  const std::string summary = ReadAll(setup.dir.File("run/eval_summary.json"));
  EXPECT_NE(summary.find("\"stacked_blocks\": "), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"stacked_blocks_stochastic\": "), std::string::npos) << summary;
}

}  // namespace
}  // namespace spirl::actor
