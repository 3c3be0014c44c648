// Kitchen end to end at toy scale: collect a few scripted episodes, pretrain the closed-loop
// skill model of pretrain_kitchen.pbtxt's shape for a few steps, run SacTrainer (what `spirl
// train` runs) for a few hundred environment steps on the ordered four-subtask task, find
// the subtasks_completed metric in metrics.csv, and render the trained policy with `spirl
// render-kitchen --run`. Plumbing only: nothing here has to learn.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "collect/kitchen/kitchen_collector.h"
#include "common/config/train_config.h"
#include "common/dataset/dataset_writer.h"
#include "common/io/temp_dir.h"
#include "common/io/tensor_io.h"
#include "env_spec/env_spec.h"
#include "learner/pretrain/pretrainer.h"
#include "learner/sac/agent_factory.h"
#include "tests/shell_command.h"
#include "train/policy_export.h"
#include "train/sac_trainer.h"
#include "train/trained_policy.h"

namespace spirl::train {
namespace {

using ::spirl::testing_support::RunShellCommand;

TEST(KitchenSmokeTest, CollectPretrainTrainThenRenderTheTrainedPolicy) {
  auto dir = io::TempDirectory::Create("spirl_kitchen_smoke_");
  ASSERT_TRUE(dir.ok());
  const std::string data = dir->File("kitchen.spirlds");
  {
    collect::KitchenCollectOptions collect;
    collect.num_episodes = 6;
    collect.num_workers = 1;
    collect.seed = 5;
    auto writer = dataset::DatasetWriter::Create(data, collect::KitchenDatasetHeader(collect));
    ASSERT_TRUE(writer.ok()) << writer.status().ToString();
    auto summary = collect::CollectKitchenEpisodes(
        collect, [&](const dataset::Episode& e) { return (*writer)->Append(e); });
    ASSERT_TRUE(summary.ok()) << summary.status().ToString();
    ASSERT_TRUE((*writer)->Close().ok());
  }
  {
    proto::PretrainConfig c;
    c.set_dataset(data);
    c.mutable_run()->set_run_dir(dir->File("skills"));
    c.mutable_run()->set_log_level("warn");
    proto::SkillModelConfig* m = c.mutable_model();
    m->set_decoder(proto::SkillModelConfig::CLOSED_LOOP);
    m->set_hidden(32);
    m->set_closed_loop_layers(2);
    m->set_prior_layers(2);
    c.set_beta(5e-4f);
    c.set_grad_clip_norm(1.0f);
    c.set_validation_fraction(0.34f);  // 2 of the 6 episodes
    c.set_steps(40);
    c.set_batch_size(16);
    c.set_log_every(20);
    c.set_validation_every(40);
    c.set_validation_batches(2);
    c.set_checkpoint_every(40);
    auto pretrainer = learner::Pretrainer::Create(c, false);
    ASSERT_TRUE(pretrainer.ok()) << pretrainer.status().ToString();
    EXPECT_EQ((*pretrainer)->data().domain(), "kitchen");
    auto losses = (*pretrainer)->Run();
    ASSERT_TRUE(losses.ok()) << losses.status().ToString();
    EXPECT_TRUE(std::isfinite(losses->total));
  }
  proto::TrainConfig c;
  c.set_skill_model(dir->File("skills"));
  c.mutable_run()->set_run_dir(dir->File("train"));
  c.mutable_run()->set_seed(2);
  c.mutable_run()->set_log_level("warn");
  c.mutable_kitchen();  // the target task: four subtasks in order, 280 steps
  c.mutable_agent()->set_method(proto::SPIRL);
  c.mutable_agent()->set_target_divergence(5.0f);
  c.mutable_agent()->set_batch_size(16);
  c.mutable_agent()->add_critic_hidden(32);
  c.mutable_agent()->add_critic_hidden(32);
  c.set_warmup_transitions(20);
  c.set_env_steps(300);
  c.set_eval_every(300);
  c.set_eval_episodes(1);
  c.set_checkpoint_every(1000000);
  auto trainer = SacTrainer::Create(c);
  ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
  auto result = trainer->get()->Run();
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_GE((*trainer)->env_steps(), 300);
  EXPECT_GE(result->mean_score, 0.0);
  EXPECT_LE(result->mean_score, 4.0);

  std::ifstream csv(dir->File("train/metrics.csv"));
  ASSERT_TRUE(csv.good());
  std::string header;
  std::getline(csv, header);
  EXPECT_NE(header.find(",subtasks_completed,"), std::string::npos) << header;
  EXPECT_NE(header.find(",subtasks_completed_stochastic"), std::string::npos) << header;
  EXPECT_NE(header.find(",q_min,q_max,kl_std,q_out_of_bounds_updates"), std::string::npos)
      << header;

  // The exported agent (train/policy_export.h) plays the same episodes as the run itself,
  // from a directory of its own with the policy's tensors only.
  {
    PolicyExportOptions options;
    options.run_dir = dir->File("train");
    options.out_dir = dir->File("exported/spirl_s2");
    auto exported = ExportPolicy(options);
    ASSERT_TRUE(exported.ok()) << exported.status().ToString();
    EXPECT_EQ(exported->skill_model, "skill_model");
    EXPECT_GT(exported->copied_bytes, 0);
    EXPECT_LT(exported->agent_bytes,
              static_cast<int64_t>(std::filesystem::file_size(dir->File("train/agent.spirlts"))));
    auto original = TrainedPolicy::Load(dir->File("train"));
    auto copy = TrainedPolicy::Load(dir->File("exported/spirl_s2"));
    ASSERT_TRUE(original.ok() && copy.ok());
    for (bool stochastic : {false, true}) {
      const envs::EpisodeResult a = (*original)->Play(3, stochastic),
                                b = (*copy)->Play(3, stochastic);
      EXPECT_EQ(a.length, b.length);
      EXPECT_EQ(a.ret, b.ret);
      EXPECT_EQ(a.score, b.score);
    }
    // A second export sharing the first one's skill model by relative path.
    options.out_dir = dir->File("exported/spirl_s3");
    options.skill_model_path = "../spirl_s2/skill_model";
    auto shared = ExportPolicy(options);
    ASSERT_TRUE(shared.ok()) << shared.status().ToString();
    EXPECT_EQ(shared->copied_bytes, 0);
    // ... which must hold the run's model: a directory without it is refused, by name.
    options.out_dir = dir->File("exported/spirl_s4");
    options.skill_model_path = "../nowhere";
    auto refused = ExportPolicy(options);
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.status().code(), StatusCode::kFailedPrecondition);
    EXPECT_NE(refused.status().message().find("nowhere"), std::string::npos)
        << refused.status().ToString();
  }

  // The prior alone (`spirl evaluate --prior`) plays exactly as the prior-initialised policy of
  // an agent that has had no update: here an untrained agent of the same config, saved as an
  // agent file.
  {
    proto::TrainConfig resolved = c;
    ASSERT_TRUE(config::ValidateTrainConfig(&resolved).ok());
    auto models = learner::LoadPretrainedModels(resolved);
    ASSERT_TRUE(models.ok()) << models.status().ToString();
    auto spec = envs::EnvSpecFor(resolved);
    ASSERT_TRUE(spec.ok()) << spec.status().ToString();
    auto untrained =
        learner::CreateSacAgent(resolved, *models, spec->observation, spec->action.dim);
    ASSERT_TRUE(untrained.ok()) << untrained.status().ToString();
    proto::TensorSet set;
    Status packed = io::PackTensors((*untrained)->CheckpointTensors(), &set);
    ASSERT_TRUE(packed.ok()) << packed.ToString();
    ASSERT_TRUE(io::SaveTensorSet(dir->File("untrained.spirlts"), set).ok());
    auto initial = TrainedPolicy::Load(dir->File("train"), dir->File("untrained.spirlts"));
    auto trained = TrainedPolicy::Load(dir->File("train"));
    auto prior = TrainedPolicy::LoadPrior(dir->File("train"));
    ASSERT_TRUE(initial.ok() && trained.ok()) << initial.status().ToString();
    ASSERT_TRUE(prior.ok()) << prior.status().ToString();
    int differs_from_trained = 0;
    for (uint64_t seed : {3, 4}) {
      for (bool stochastic : {false, true}) {
        std::vector<float> initial_obs, prior_obs, trained_obs;
        auto record = [](std::vector<float>* out) {
          return [out](int, std::span<const float> obs) {
            out->insert(out->end(), obs.begin(), obs.end());
          };
        };
        const envs::EpisodeResult a = (*initial)->Play(seed, stochastic, record(&initial_obs));
        const envs::EpisodeResult b = (*prior)->Play(seed, stochastic, record(&prior_obs));
        (*trained)->Play(seed, stochastic, record(&trained_obs));
        EXPECT_EQ(a.length, b.length);
        EXPECT_EQ(a.ret, b.ret);
        EXPECT_EQ(initial_obs, prior_obs) << "seed " << seed << " stochastic " << stochastic;
        differs_from_trained += trained_obs != prior_obs;
      }
    }
    EXPECT_GT(differs_from_trained, 0) << "the check cannot tell the prior from a trained agent";
    // A TrainConfig file works too; flat SAC has no prior.
    auto from_file = TrainedPolicy::LoadPrior(dir->File("train/config.pbtxt"));
    ASSERT_TRUE(from_file.ok()) << from_file.status().ToString();
    EXPECT_EQ((*from_file)->Play(3, false).ret, (*prior)->Play(3, false).ret);
    proto::TrainConfig flat_sac = c;
    flat_sac.mutable_agent()->set_method(proto::FLAT_SAC);
    flat_sac.mutable_run()->set_run_dir(dir->File("flat_sac"));
    std::ofstream(dir->File("flat_sac.pbtxt")) << flat_sac.DebugString();
    auto refused = TrainedPolicy::LoadPrior(dir->File("flat_sac.pbtxt"));
    ASSERT_FALSE(refused.ok());
    EXPECT_NE(refused.status().message().find("FLAT_SAC has no prior"), std::string::npos)
        << refused.status().ToString();
  }

  // A run whose Q leaves the bounds stops with a clear error once stop_on_q_out_of_bounds'
  // patience is spent (bounds set below a fresh critic's Q ~ 0 stand in for a diverged run).
  {
    proto::TrainConfig diverging = c;
    diverging.mutable_run()->set_run_dir(dir->File("diverging"));
    diverging.mutable_agent()->set_q_min(-10.0f);
    diverging.mutable_agent()->set_q_max(-5.0f);
    diverging.set_stop_on_q_out_of_bounds(true);
    diverging.set_env_steps(30000);  // 10-step skills: ~3,000 updates, more than the patience
    diverging.set_eval_every(30000);
    auto stopped = SacTrainer::Create(diverging);
    ASSERT_TRUE(stopped.ok()) << stopped.status().ToString();
    auto run = (*stopped)->Run();
    ASSERT_FALSE(run.ok());
    EXPECT_EQ(run.status().code(), StatusCode::kFailedPrecondition) << run.status().ToString();
    EXPECT_NE(run.status().message().find("1000 updates in a row"), std::string::npos)
        << run.status().ToString();
    EXPECT_NE(run.status().message().find("[-10, -5]"), std::string::npos)
        << run.status().ToString();
    EXPECT_LT((*stopped)->env_steps(), 20000);  // stopped at the patience, not the budget
    EXPECT_TRUE(std::filesystem::exists(dir->File("diverging/checkpoint.spirlts")));
  }

  if (!std::filesystem::exists(SPIRL_BINARY)) return;
  // Leak checks are off in the child: Mesa's unloaded GL driver leaks (.ci/run).
  const std::string png = dir->File("policy.png");
  std::string out;
  const int rc = RunShellCommand("ASAN_OPTIONS=detect_leaks=0 " + std::string(SPIRL_BINARY) +
                                     " render-kitchen --run " + dir->File("train") +
                                     " --frames 2 --width 64 --height 48 -o " + png + " 2>&1",
                                 &out);
  if (rc != 0 && out.find("EGL") != std::string::npos) {
    GTEST_LOG_(INFO) << "no off-screen GL here, render not checked: " << out;
    return;
  }
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("deterministic policy episode of"), std::string::npos) << out;
  std::ifstream picture(png, std::ios::binary);
  char signature[8] = {};
  picture.read(signature, 8);
  EXPECT_EQ(std::string(signature + 1, 3), "PNG") << png;
}

}  // namespace
}  // namespace spirl::train
