// `spirl train` end to end at toy scale: collect a small maze dataset, pretrain a small skill
// model, then run SPiRL on the demo maze for a short fixed-seed budget. The trained policy's
// return (steps spent at the goal) must clearly beat the untrained, prior-initialised one.
// ctest runs every test in its own process, so the dataset and models the tests share are
// made once per ctest run by SacTrainerModelsTest, the setup test of the ctest fixture
// sac_trainer_models (tests/CMakeLists.txt), into $SPIRL_SAC_TRAINER_MODELS; run directly
// (the variable unset), SacTrainerTest makes them itself.

#include "train/sac_trainer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "collect/maze_collector.h"
#include "collect/maze_dataset_meta.h"
#include "common/dataset/dataset_writer.h"
#include "common/io/temp_dir.h"
#include "common/io/tensor_io.h"
#include "envs/env_factory.h"
#include "learner/pretrain/flat_prior_trainer.h"
#include "learner/pretrain/pretrainer.h"
#include "tests/shell_command.h"
#include "train/policy_evaluation.h"
#include "train/trained_policy.h"
#include "train/value_trace.h"

namespace spirl::train {
namespace {

// The environment variable naming the shared models' directory (set by ctest).
constexpr char kModelsVariable[] = "SPIRL_SAC_TRAINER_MODELS";
// The flat prior's validation NLL before and after training; written last, so a directory
// holding it is complete.
constexpr char kFlatNllFile[] = "flat_nll.txt";

// Collects 200 scripted maze episodes into `dir`/maze.spirlds, pretrains a small skill model
// into `dir`/skills and the flat prior of the flat-prior and BC + SAC baselines into
// `dir`/flat, then writes kFlatNllFile. Fails the current test on error.
void MakeSharedModels(const std::string& dir) {
  collect::MazeCollectOptions collect;
  collect.num_episodes = 200;
  collect.seed = 5;
  const std::string data = dir + "/maze.spirlds";
  auto writer = dataset::DatasetWriter::Create(data, collect::MazeDatasetHeader(collect));
  ASSERT_TRUE(writer.ok());
  auto summary = collect::CollectMazeEpisodes(
      collect, [&](const dataset::Episode& e) { return (*writer)->Append(e); });
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  ASSERT_TRUE((*writer)->Close().ok());
  proto::PretrainConfig pretrain;
  pretrain.set_dataset(data);
  pretrain.mutable_run()->set_run_dir(dir + "/skills");
  pretrain.mutable_run()->set_log_level("warn");
  pretrain.mutable_model()->set_hidden(64);
  pretrain.mutable_model()->set_prior_layers(3);
  pretrain.set_steps(3000);
  pretrain.set_batch_size(64);
  pretrain.set_log_every(500);
  pretrain.set_validation_every(3000);
  pretrain.set_checkpoint_every(3000);
  auto trainer = learner::Pretrainer::Create(pretrain, false);
  ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
  ASSERT_TRUE((*trainer)->Run().ok());
  // The flat p(a|s) of the flat-prior and BC + SAC baselines.
  pretrain.set_flat(true);
  pretrain.mutable_run()->set_run_dir(dir + "/flat");
  pretrain.set_steps(1000);
  pretrain.set_validation_every(1000);
  pretrain.set_checkpoint_every(1000);
  auto flat = learner::FlatPriorTrainer::Create(pretrain);
  ASSERT_TRUE(flat.ok()) << flat.status().ToString();
  const double untrained = (*flat)->ValidationNll();
  auto trained = (*flat)->Run();
  ASSERT_TRUE(trained.ok()) << trained.status().ToString();
  char nll[64];
  std::snprintf(nll, sizeof(nll), "%.17g %.17g\n", untrained, *trained);
  std::ofstream(dir + "/" + kFlatNllFile) << nll;
}

// The setup test of the ctest fixture sac_trainer_models: makes the shared models once per
// ctest run, replacing what an earlier run left. Run directly, it has nothing to do.
TEST(SacTrainerModelsTest, AreMadeOnceForTheWholeSuite) {
  const char* dir = std::getenv(kModelsVariable);
  if (dir == nullptr) GTEST_SKIP() << kModelsVariable << " is unset: SacTrainerTest makes its own";
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
  ASSERT_TRUE(std::filesystem::create_directories(dir)) << dir;
  MakeSharedModels(dir);
  EXPECT_TRUE(std::filesystem::exists(std::string(dir) + "/" + kFlatNllFile));
}

// A small skill model and flat prior trained on 200 scripted maze episodes, shared by the
// tests below (read from $SPIRL_SAC_TRAINER_MODELS when complete there, else made here);
// each test process writes its runs in its own scratch directory.
class SacTrainerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto dir = io::TempDirectory::Create("spirl_sac_");
    ASSERT_TRUE(dir.ok());
    dir_ = new io::TempDirectory(std::move(dir).value());
    const char* shared = std::getenv(kModelsVariable);
    if (shared != nullptr && std::filesystem::exists(std::string(shared) + "/" + kFlatNllFile)) {
      models_ = shared;
    } else {
      models_ = dir_->File("models");
      ASSERT_TRUE(std::filesystem::create_directories(models_));
      MakeSharedModels(models_);
      if (HasFatalFailure()) return;
    }
    std::ifstream nll(models_ + "/" + kFlatNllFile);
    ASSERT_TRUE(nll >> flat_nll_before_ >> flat_nll_after_) << models_;
  }
  static void TearDownTestSuite() { delete dir_; }

  static proto::TrainConfig SmallTrainConfig(const std::string& run, proto::SacMethod method) {
    proto::TrainConfig c;
    c.set_skill_model(models_ + "/skills");
    c.set_flat_prior(models_ + "/flat");
    c.mutable_run()->set_run_dir(dir_->File(run));
    c.mutable_run()->set_seed(1);
    c.mutable_run()->set_log_level("warn");
    c.mutable_env()->set_layout("demo");
    c.mutable_env()->set_episode_length(2000);
    c.mutable_agent()->set_method(method);
    c.mutable_agent()->set_batch_size(64);
    c.mutable_agent()->add_critic_hidden(64);
    c.mutable_agent()->add_critic_hidden(64);
    c.set_warmup_transitions(400);
    // 100k steps: at 60k one of four seeds was still at 0; at 100k seeds 1-4 all succeed.
    c.set_env_steps(100000);
    c.set_eval_every(100000);
    c.set_eval_episodes(6);
    return c;
  }

  static io::TempDirectory* dir_;  // this process's runs (and models, when made here)
  static std::string models_;      // the shared models' directory
  static double flat_nll_before_, flat_nll_after_;
};
io::TempDirectory* SacTrainerTest::dir_ = nullptr;
std::string SacTrainerTest::models_;
double SacTrainerTest::flat_nll_before_ = 0;
double SacTrainerTest::flat_nll_after_ = 0;

TEST_F(SacTrainerTest, FlatPriorLearnsTheDatasetActions) {
  // Behaviour cloning of the scripted controller: the validation NLL of u = atanh(a) drops.
  EXPECT_LT(flat_nll_after_, flat_nll_before_ - 1.0)
      << flat_nll_before_ << " -> " << flat_nll_after_;
  auto loaded = model::LoadFlatPrior(models_ + "/flat");
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(loaded->spec.model().latent_dim(), 2u);
}

TEST_F(SacTrainerTest, ShortSpirlRunOnTheDemoMazeBeatsTheUntrainedPolicy) {
  auto trainer = SacTrainer::Create(SmallTrainConfig("spirl", proto::SPIRL));
  ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
  const envs::EpisodeSummary before = (*trainer)->Evaluate(/*deterministic=*/true, /*round=*/99);
  auto after = (*trainer)->Run();
  ASSERT_TRUE(after.ok()) << after.status().ToString();
  EXPECT_GT(after->mean_return, before.mean_return + 50.0)
      << "return before " << before.mean_return << " after " << after->mean_return;
  EXPECT_GE(after->success_rate, before.success_rate);
  RecordProperty("return_before", std::to_string(before.mean_return));
  RecordProperty("return_after", std::to_string(after->mean_return));
}

TEST_F(SacTrainerTest, BaselineConfigsRun) {
  for (proto::SacMethod method : {proto::SSP_NO_PRIOR, proto::SSP_ENTROPY, proto::FLAT_SAC,
                                  proto::FLAT_PRIOR, proto::BC_SAC}) {
    proto::TrainConfig c = SmallTrainConfig(proto::SacMethod_Name(method), method);
    c.set_env_steps(2000);
    c.set_eval_every(2000);
    c.set_eval_episodes(1);
    c.set_warmup_transitions(200);
    auto trainer = SacTrainer::Create(c);
    ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
    auto result = (*trainer)->Run();
    ASSERT_TRUE(result.ok()) << proto::SacMethod_Name(method) << ": " << result.status().ToString();
    EXPECT_GT((*trainer)->updates(), 0);
  }
}

TEST_F(SacTrainerTest, ResumedRunReproducesAnUninterruptedRunExactly) {
  auto config = [&](const std::string& run, uint64_t env_steps) {
    proto::TrainConfig c = SmallTrainConfig(run, proto::SPIRL);
    c.mutable_env()->set_episode_length(400);  // 40 skills: checkpoints land on episode ends
    c.set_warmup_transitions(400);
    c.set_env_steps(env_steps);
    c.set_eval_every(2000);
    c.set_eval_episodes(1);
    c.set_checkpoint_every(4000);
    c.set_checkpoint_replay(true);
    return c;
  };
  auto straight = SacTrainer::Create(config("straight", 8000));
  ASSERT_TRUE(straight.ok()) << straight.status().ToString();
  ASSERT_TRUE((*straight)->Run().ok());
  {
    auto first = SacTrainer::Create(config("resumed", 4000));
    ASSERT_TRUE(first.ok());
    ASSERT_TRUE((*first)->Run().ok());
  }
  proto::TrainConfig changed = config("resumed", 8000);
  changed.mutable_agent()->set_tau(0.5f);
  EXPECT_FALSE(SacTrainer::Create(changed, /*resume=*/true).ok());
  auto resumed = SacTrainer::Create(config("resumed", 8000), /*resume=*/true);
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  EXPECT_EQ((*resumed)->env_steps(), 4000);
  ASSERT_TRUE((*resumed)->Run().ok());
  EXPECT_EQ((*resumed)->updates(), (*straight)->updates());
  std::vector<io::NamedTensor> a = (*straight)->agent().CheckpointTensors();
  std::vector<io::NamedTensor> b = (*resumed)->agent().CheckpointTensors();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(*a[i].value, *b[i].value) << a[i].name;
  EXPECT_EQ((*straight)->CounterValues(), (*resumed)->CounterValues());
}

TEST_F(SacTrainerTest, ARunEndingOrStoppedInsideAnEpisodeCanBeExtended) {
  // 2,100 steps of 400-step episodes end inside the sixth episode, before any periodic
  // checkpoint: the end-of-run checkpoint is what --resume continues from.
  auto config = [&](uint64_t env_steps) {
    proto::TrainConfig c = SmallTrainConfig("extended", proto::SPIRL);
    c.mutable_env()->set_episode_length(400);
    c.set_warmup_transitions(200);
    c.set_env_steps(env_steps);
    c.set_eval_every(1000);
    c.set_eval_episodes(1);
    c.set_checkpoint_every(100000);
    return c;
  };
  {
    auto first = SacTrainer::Create(config(2100));
    ASSERT_TRUE(first.ok()) << first.status().ToString();
    ASSERT_TRUE((*first)->Run().ok());
  }
  // A copy of the run directory continues on its own, from the same checkpoint.
  std::filesystem::copy(dir_->File("extended"), dir_->File("extended_copy"),
                        std::filesystem::copy_options::recursive);
  proto::TrainConfig copied = config(3000);
  copied.mutable_run()->set_run_dir(dir_->File("extended_copy"));
  auto from_copy = SacTrainer::Create(copied, /*resume=*/true);
  ASSERT_TRUE(from_copy.ok()) << from_copy.status().ToString();
  EXPECT_EQ((*from_copy)->env_steps(), 2100);
  ASSERT_TRUE((*from_copy)->Run().ok());
  EXPECT_EQ((*from_copy)->env_steps(), 3000);
  // Anything else changed is refused, naming the field.
  proto::TrainConfig changed = config(4000);
  changed.mutable_agent()->set_tau(0.5f);
  auto refused = SacTrainer::Create(changed, /*resume=*/true);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("agent.tau"), std::string::npos)
      << refused.status().ToString();

  auto longer = SacTrainer::Create(config(4000), /*resume=*/true);
  ASSERT_TRUE(longer.ok()) << longer.status().ToString();
  EXPECT_EQ((*longer)->env_steps(), 2100);
  EXPECT_EQ((*longer)->updates(), 210);
  ASSERT_TRUE((*longer)->Run().ok());
  EXPECT_EQ((*longer)->env_steps(), 4000);
  EXPECT_EQ((*longer)->updates(), 400);

  // A stop writes a checkpoint too, where it stops.
  proto::TrainConfig stopped = config(4000);
  stopped.mutable_run()->set_run_dir(dir_->File("stopped"));
  auto trainer = SacTrainer::Create(stopped);
  ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
  const std::atomic<bool> stop{true};
  EXPECT_EQ((*trainer)->Run(&stop).status().code(), StatusCode::kCancelled);
  stopped.set_env_steps(1000);
  auto resumed = SacTrainer::Create(stopped, /*resume=*/true);
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  ASSERT_TRUE((*resumed)->Run().ok());
  EXPECT_EQ((*resumed)->env_steps(), 1000);
}

TEST_F(SacTrainerTest, EvaluatingTheSavedAgentReproducesTheTrainersEvaluation) {
  // `spirl evaluate` plays the run's agent.spirlts; on the trainer's own episode seeds it
  // must give exactly what the trainer's in-memory agent gives, for skill and flat agents.
  for (proto::SacMethod method : {proto::SPIRL, proto::FLAT_PRIOR}) {
    const std::string run = "evaluated_" + proto::SacMethod_Name(method);
    proto::TrainConfig c = SmallTrainConfig(run, method);
    c.set_env_steps(2000);
    c.set_eval_every(2000);
    c.set_eval_episodes(3);
    c.set_warmup_transitions(200);
    auto trainer = SacTrainer::Create(c);
    ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
    ASSERT_TRUE((*trainer)->Run().ok());
    const uint64_t round = 7;
    const envs::EpisodeSummary det = (*trainer)->Evaluate(true, round),
                               sto = (*trainer)->Evaluate(false, round);

    auto policy = train::TrainedPolicy::Load(dir_->File(run));
    ASSERT_TRUE(policy.ok()) << policy.status().ToString();
    train::EvaluationOptions options;
    options.episodes = 3;
    options.episode_seed = [&](int e, bool stochastic) {
      return envs::EvaluationSeed(round, e, stochastic);
    };
    auto modes = train::EvaluatePolicy(**policy, options);
    ASSERT_TRUE(modes.ok()) << modes.status().ToString();
    ASSERT_EQ(modes->size(), 2u);
    EXPECT_FALSE((*modes)[0].stochastic);
    EXPECT_NEAR((*modes)[0].mean_return, det.mean_return, 1e-9) << proto::SacMethod_Name(method);
    EXPECT_NEAR((*modes)[0].success_rate, det.success_rate, 1e-9);
    EXPECT_NEAR((*modes)[1].mean_return, sto.mean_return, 1e-9) << proto::SacMethod_Name(method);
    EXPECT_NEAR((*modes)[1].success_rate, sto.success_rate, 1e-9);
    // Some of these episodes reach the goal (return > 0), or equal returns would prove little.
    EXPECT_GT(det.mean_return + sto.mean_return, 0.0) << proto::SacMethod_Name(method);

    // Temperature 0: a Gaussian policy's samples are its mean, so stochastic play is the
    // deterministic episode; 1 is the policy's own sampling, and other values differ.
    const envs::EpisodeResult mean_play = (*policy)->Play(11, /*stochastic=*/false);
    const envs::EpisodeResult sampled = (*policy)->Play(11, /*stochastic=*/true);
    (*policy)->set_temperature(0.0f);
    EXPECT_EQ((*policy)->Play(11, true).ret, mean_play.ret) << proto::SacMethod_Name(method);
    EXPECT_EQ((*policy)->Play(11, true).length, mean_play.length);
    (*policy)->set_temperature(1.0f);
    EXPECT_EQ((*policy)->Play(11, true).ret, sampled.ret) << proto::SacMethod_Name(method);
    EXPECT_NE(sampled.ret, mean_play.ret) << "the check needs samples that differ from the mean";

    options.episodes = 0;
    EXPECT_EQ(train::EvaluatePolicy(**policy, options).status().code(),
              StatusCode::kInvalidArgument);
    options.episodes = 1;
    options.deterministic = options.stochastic = false;
    EXPECT_EQ(train::EvaluatePolicy(**policy, options).status().code(),
              StatusCode::kInvalidArgument);
  }

  // The command: one JSON line with the requested mode only; bad flags exit 2 naming them.
  std::string out;
  ASSERT_EQ(testing_support::RunShellCommand(std::string(SPIRL_BINARY) + " evaluate " +
                                                 dir_->File("evaluated_SPIRL") +
                                                 " --episodes 2 --mode deterministic 2>/dev/null",
                                             &out),
            0)
      << out;
  EXPECT_NE(out.find("\"deterministic\":{\"success_rate\":"), std::string::npos) << out;
  EXPECT_EQ(out.find("stochastic"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(
      testing_support::RunShellCommand(std::string(SPIRL_BINARY) + " evaluate " +
                                           dir_->File("evaluated_SPIRL") + " --episodes 0 2>&1",
                                       &out),
      2);
  EXPECT_NE(out.find("--episodes"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(
      testing_support::RunShellCommand(std::string(SPIRL_BINARY) + " evaluate " +
                                           dir_->File("evaluated_SPIRL") + " --temperature 11 2>&1",
                                       &out),
      2);
  EXPECT_NE(out.find("--temperature"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(testing_support::RunShellCommand(
                std::string(SPIRL_BINARY) + " evaluate " + models_ + "/skills 2>&1", &out),
            2);
  EXPECT_NE(out.find("config.pbtxt"), std::string::npos) << out;
  // --prior: the run's prior alone, from the run directory or its config file; not with --agent,
  // and a config file is not a run directory without it.
  out.clear();
  ASSERT_EQ(testing_support::RunShellCommand(std::string(SPIRL_BINARY) + " evaluate " +
                                                 dir_->File("evaluated_SPIRL") +
                                                 "/config.pbtxt --prior --episodes 2 2>/dev/null",
                                             &out),
            0)
      << out;
  EXPECT_NE(out.find("\"policy\":\"prior\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"stochastic\":{\"success_rate\":"), std::string::npos) << out;
  EXPECT_EQ(out.find("temperature"), std::string::npos) << out;
  out.clear();
  ASSERT_EQ(testing_support::RunShellCommand(
                std::string(SPIRL_BINARY) + " evaluate " + dir_->File("evaluated_SPIRL") +
                    "/config.pbtxt --prior --episodes 1 --temperature 0.5 2>/dev/null",
                &out),
            0)
      << out;
  EXPECT_NE(out.find("\"temperature\":0.5"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(testing_support::RunShellCommand(std::string(SPIRL_BINARY) + " evaluate " +
                                                 dir_->File("evaluated_SPIRL") +
                                                 " --prior --agent x.spirlts 2>&1",
                                             &out),
            2);
  EXPECT_NE(out.find("--agent"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(
      testing_support::RunShellCommand(std::string(SPIRL_BINARY) + " evaluate " +
                                           dir_->File("evaluated_SPIRL") + "/config.pbtxt 2>&1",
                                       &out),
      2);
  EXPECT_NE(out.find("not a run directory"), std::string::npos) << out;
}

TEST_F(SacTrainerTest, KeptEvaluationAgentsAreTheAgentsOfTheirEvaluations) {
  // keep_eval_agents: one agent file per evaluation (one per metrics.csv row), named by its env
  // steps; the last is the final agent.spirlts byte for byte, the first the untrained policy.
  proto::TrainConfig c = SmallTrainConfig("kept_agents", proto::SPIRL);
  c.set_env_steps(3000);
  c.set_eval_every(1000);
  c.set_eval_episodes(1);
  c.set_warmup_transitions(200);
  c.set_keep_eval_agents(true);
  auto trainer = SacTrainer::Create(c);
  ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
  ASSERT_TRUE((*trainer)->Run().ok());
  const std::string run = dir_->File("kept_agents");
  std::vector<std::pair<int64_t, std::string>> kept;  // (env steps, path)
  for (const auto& entry : std::filesystem::directory_iterator(run + "/agents")) {
    const std::string name = entry.path().filename().string();
    ASSERT_EQ(name.rfind("agent_", 0), 0u) << name;
    kept.emplace_back(std::stoll(name.substr(6)), entry.path().string());
  }
  std::sort(kept.begin(), kept.end());
  std::ifstream metrics(run + "/metrics.csv");
  int rows = -1;  // the header
  for (std::string line; std::getline(metrics, line);) ++rows;
  ASSERT_GE(kept.size(), 3u);
  EXPECT_EQ(static_cast<int>(kept.size()), rows);
  EXPECT_EQ(kept.front().first, 0);
  EXPECT_EQ(kept.back().first, (*trainer)->env_steps());
  auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(bytes(kept.back().second), bytes(run + "/agent.spirlts"));
  EXPECT_NE(bytes(kept.front().second), bytes(run + "/agent.spirlts"));
  std::string out;
  EXPECT_EQ(testing_support::RunShellCommand(std::string(SPIRL_BINARY) + " evaluate " + run +
                                                 " --agent " + kept.front().second +
                                                 " --episodes 1 2>/dev/null",
                                             &out),
            0)
      << out;
  EXPECT_NE(out.find("\"deterministic\":{\"success_rate\":"), std::string::npos) << out;
}

TEST_F(SacTrainerTest, ValueTraceReadsTheRunsOwnCritics) {
  // `spirl value-trace`: the agent file's critics, evaluated at the actions its policy takes,
  // give the Q the trainer's in-memory agent gives; the returns follow the trace's rewards.
  proto::TrainConfig c = SmallTrainConfig("value_trace", proto::SPIRL);
  c.set_env_steps(2000);
  c.set_eval_every(2000);
  c.set_eval_episodes(1);
  c.set_warmup_transitions(200);
  c.set_keep_eval_agents(true);
  auto trainer = SacTrainer::Create(c);
  ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
  ASSERT_TRUE((*trainer)->Run().ok());
  const std::string run = dir_->File("value_trace");
  ValueTraceOptions options;
  options.episodes = 2;
  auto trace = TraceValues(run, "", options);
  ASSERT_TRUE(trace.ok()) << trace.status().ToString();
  ASSERT_GT(trace->size(), 2u);

  // The first decision of episode 0, recomputed with the trainer's agent.
  learner::SacAgent& agent = (*trainer)->agent();
  auto env = envs::MakeEnv(c);
  ASSERT_TRUE(env.ok());
  const uint64_t seed = EvaluationEpisodeSeed(0, 0, /*stochastic=*/false);
  std::vector<float> obs((*env)->observation_spec().dim);
  (*env)->Reset(seed, obs);
  nn::Rng rng(seed);
  const nn::Vector z = agent.Act(obs, &rng, /*deterministic=*/true);
  const nn::Matrix q = agent.CriticValues(
      Eigen::Map<const nn::Matrix>(obs.data(), static_cast<Eigen::Index>(obs.size()), 1),
      Eigen::Map<const nn::Matrix>(z.data(), z.size(), 1));
  const TracedDecision& first = trace->front();
  EXPECT_EQ(first.episode, 0);
  EXPECT_EQ(first.step, 0);
  EXPECT_NEAR(first.q0, q(0, 0), 1e-4 * (1 + std::abs(q(0, 0))));
  EXPECT_NEAR(first.q1, q(1, 0), 1e-4 * (1 + std::abs(q(1, 0))));
  EXPECT_NE(first.q0, first.q1);         // two critics, not one read twice
  ASSERT_EQ(first.position.size(), 2u);  // the maze's position part

  // Within each episode: steps advance by H, only the last decision is done, and the soft
  // return is r + gamma (G' - alpha D') back from the end.
  const double gamma = agent.config().gamma(), alpha = agent.alpha();
  int episodes_seen = 0;
  for (size_t k = 0; k < trace->size(); ++k) {
    const TracedDecision& d = (*trace)[k];
    const bool last = k + 1 == trace->size() || (*trace)[k + 1].episode != d.episode;
    EXPECT_EQ(d.done, last) << k;
    if (last) {
      ++episodes_seen;
      EXPECT_DOUBLE_EQ(d.soft_return, d.reward) << k;
      continue;
    }
    const TracedDecision& next = (*trace)[k + 1];
    EXPECT_EQ(next.step, d.step + 10) << k;
    EXPECT_NEAR(d.soft_return, d.reward + gamma * (next.soft_return - alpha * next.divergence),
                1e-6 * (1 + std::abs(d.soft_return)))
        << k;
  }
  EXPECT_EQ(episodes_seen, 2);

  // Judged by the untrained agent's critics: the same path (the acting policy is the same),
  // other values.
  options.critic_agent_path = run + "/agents/agent_0.spirlts";
  auto judged = TraceValues(run, "", options);
  ASSERT_TRUE(judged.ok()) << judged.status().ToString();
  ASSERT_EQ(judged->size(), trace->size());
  EXPECT_EQ(judged->back().position, trace->back().position);
  EXPECT_NE(judged->front().q0, first.q0);
  options.critic_agent_path.clear();

  // A file with the policy alone (what `spirl export` keeps) has no critics to trace.
  auto saved = io::LoadTensorSet(run + "/agent.spirlts");
  ASSERT_TRUE(saved.ok());
  const std::string policy_only = dir_->File("policy_only.spirlts");
  ASSERT_TRUE(io::SaveTensorSet(policy_only, PolicyTensorsOf(*saved, agent.policy())).ok());
  auto refused = TraceValues(run, policy_only, options);
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().ToString().find("critics"), std::string::npos)
      << refused.status().ToString();
}

TEST(SacTrainerConfigTest, MissingSkillModelIsReported) {
  proto::TrainConfig c;
  c.set_skill_model("/nonexistent/skills");
  c.mutable_run()->set_run_dir("/tmp/unused");
  auto trainer = SacTrainer::Create(c);
  ASSERT_FALSE(trainer.ok());
  EXPECT_EQ(trainer.status().code(), StatusCode::kNotFound) << trainer.status().ToString();
}

}  // namespace
}  // namespace spirl::train
