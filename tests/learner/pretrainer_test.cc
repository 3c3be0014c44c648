// Skill pretraining end to end on a small synthetic dataset: it learns, it resumes exactly,
// and it reports datasets that disagree with the config.

#include "learner/pretrain/pretrainer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/dataset/dataset_writer.h"
#include "common/io/temp_dir.h"
#include "common/model/skill_model_io.h"

namespace spirl::learner {
namespace {

// Episodes of a point that moves with a constant, state-dependent action: windows are easy to
// reconstruct, so a few hundred steps must beat the mean-action baseline.
std::string WriteDataset(const io::TempDirectory& dir, int episodes, int length) {
  dataset::DatasetHeader header;
  header.domain = "maze";
  header.obs_dim = 5;
  header.action_dim = 2;
  header.obs_parts = {{"position", 0, 2}, {"velocity", 2, 2}, {"walls", 4, 1}};
  const std::string path = dir.File("data.spirlds");
  auto writer = dataset::DatasetWriter::Create(path, header);
  EXPECT_TRUE(writer.ok()) << writer.status().ToString();
  nn::Rng rng(1);
  for (int e = 0; e < episodes; ++e) {
    dataset::Episode ep;
    const float ax = rng.Uniform(-1, 1), ay = rng.Uniform(-1, 1);
    float x = 0, y = 0;
    for (int t = 0; t < length; ++t) {
      const float wall = std::sin(0.1f * t + e);
      ep.observations.insert(ep.observations.end(), {x, y, ax, ay, wall});
      const float bx = ax * (1 + 0.3f * wall), by = ay;
      ep.actions.insert(ep.actions.end(), {bx, by});
      ep.rewards.push_back(0.0f);
      x += bx * 0.1f;
      y += by * 0.1f;
    }
    EXPECT_TRUE((*writer)->Append(ep).ok());
  }
  EXPECT_TRUE((*writer)->Close().ok());
  return path;
}

proto::PretrainConfig SmallConfig(const std::string& dataset, const std::string& run_dir,
                                  int steps) {
  proto::PretrainConfig c;
  c.set_dataset(dataset);
  c.mutable_run()->set_run_dir(run_dir);
  c.mutable_run()->set_seed(3);
  c.mutable_run()->set_log_level("warn");
  c.mutable_model()->set_horizon(4);
  c.mutable_model()->set_latent_dim(3);
  c.mutable_model()->set_hidden(16);
  c.mutable_model()->set_prior_layers(3);
  c.set_batch_size(16);
  c.set_steps(steps);
  c.set_log_every(10);
  c.set_checkpoint_every(20);
  c.set_validation_every(20);
  c.set_validation_batches(2);
  c.set_validation_fraction(0.2f);
  return c;
}

TEST(PretrainerTest, LearnsToReconstructBetterThanTheMeanAction) {
  auto dir = io::TempDirectory::Create("spirl_pretrain_");
  ASSERT_TRUE(dir.ok());
  const std::string data = WriteDataset(*dir, 30, 40);
  auto trainer = Pretrainer::Create(SmallConfig(data, dir->File("run"), 1500), /*resume=*/false);
  ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
  auto result = (*trainer)->Run();
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_LT(result->reconstruction, 0.5 * result->baseline_reconstruction)
      << "validation reconstruction " << result->reconstruction << " vs mean-action "
      << result->baseline_reconstruction;
  // The downstream files exist and load back into an identical model.
  auto loaded = model::LoadSkillModel(dir->File("run"));
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(loaded->spec.action_dim(), 2u);
  EXPECT_EQ(loaded->spec.prior_input_dim(), 3u);  // walls + velocity: the maze default
  nn::ParameterList original = (*trainer)->model().State(), reloaded = loaded->model->State();
  ASSERT_EQ(original.size(), reloaded.size());
  for (size_t i = 0; i < original.size(); ++i)
    EXPECT_EQ(original[i]->value, reloaded[i]->value) << original[i]->name;
}

TEST(PretrainerTest, ResumedRunReproducesAnUninterruptedRunExactly) {
  auto dir = io::TempDirectory::Create("spirl_pretrain_");
  ASSERT_TRUE(dir.ok());
  const std::string data = WriteDataset(*dir, 20, 30);

  auto straight = Pretrainer::Create(SmallConfig(data, dir->File("straight"), 60), false);
  ASSERT_TRUE(straight.ok());
  auto straight_result = (*straight)->Run();
  ASSERT_TRUE(straight_result.ok());

  {
    auto first_half = Pretrainer::Create(SmallConfig(data, dir->File("resumed"), 40), false);
    ASSERT_TRUE(first_half.ok());
    ASSERT_TRUE((*first_half)->Run().ok());
  }
  // A resume with a changed config (other than steps) is refused...
  proto::PretrainConfig changed = SmallConfig(data, dir->File("resumed"), 60);
  changed.set_beta(0.5f);
  auto refused = Pretrainer::Create(changed, /*resume=*/true);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("config differs"), std::string::npos);
  EXPECT_NE(refused.status().message().find("beta"), std::string::npos)
      << refused.status().ToString();
  // ...while the same config with more steps resumes.
  auto second_half =
      Pretrainer::Create(SmallConfig(data, dir->File("resumed"), 60), /*resume=*/true);
  ASSERT_TRUE(second_half.ok()) << second_half.status().ToString();
  EXPECT_EQ((*second_half)->step(), 40);
  auto resumed_result = (*second_half)->Run();
  ASSERT_TRUE(resumed_result.ok());

  EXPECT_EQ(resumed_result->total, straight_result->total);
  EXPECT_EQ(resumed_result->reconstruction, straight_result->reconstruction);
  nn::ParameterList a = (*straight)->model().State(), b = (*second_half)->model().State();
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i]->value, b[i]->value) << a[i]->name;
}

// run.threads: 2 runs the prior's part of each step on a second thread; the run is the same
// bit for bit, and a run may resume with another thread count.
TEST(PretrainerTest, TwoThreadsGiveTheSameRunBitForBitAndMayResumeWithOne) {
  auto dir = io::TempDirectory::Create("spirl_pretrain_");
  ASSERT_TRUE(dir.ok());
  const std::string data = WriteDataset(*dir, 20, 30);
  auto one = Pretrainer::Create(SmallConfig(data, dir->File("one"), 40), false);
  ASSERT_TRUE(one.ok());
  auto one_result = (*one)->Run();
  ASSERT_TRUE(one_result.ok());

  proto::PretrainConfig two_threads = SmallConfig(data, dir->File("two"), 20);
  two_threads.mutable_run()->set_threads(2);
  {
    auto two = Pretrainer::Create(two_threads, false);
    ASSERT_TRUE(two.ok()) << two.status().ToString();
    ASSERT_TRUE((*two)->Run().ok());
  }
  auto resumed = Pretrainer::Create(SmallConfig(data, dir->File("two"), 40), /*resume=*/true);
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  auto resumed_result = (*resumed)->Run();
  ASSERT_TRUE(resumed_result.ok());

  EXPECT_EQ(resumed_result->total, one_result->total);
  EXPECT_EQ(resumed_result->prior_nll, one_result->prior_nll);
  nn::ParameterList a = (*one)->model().State(), b = (*resumed)->model().State();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i]->value, b[i]->value) << a[i]->name;
}

TEST(PretrainerTest, PrefetchingDoesNotChangeResults) {
  auto dir = io::TempDirectory::Create("spirl_pretrain_");
  ASSERT_TRUE(dir.ok());
  const std::string data = WriteDataset(*dir, 20, 30);
  proto::PretrainConfig threaded = SmallConfig(data, dir->File("a"), 30);
  proto::PretrainConfig inline_config = SmallConfig(data, dir->File("b"), 30);
  inline_config.set_inline_loading(true);
  auto a = Pretrainer::Create(threaded, false);
  auto b = Pretrainer::Create(inline_config, false);
  ASSERT_TRUE(a.ok() && b.ok());
  auto ra = (*a)->Run();
  auto rb = (*b)->Run();
  ASSERT_TRUE(ra.ok() && rb.ok());
  EXPECT_EQ(ra->total, rb->total);
}

TEST(PretrainerTest, RejectsAPriorPartTheDatasetDoesNotHave) {
  auto dir = io::TempDirectory::Create("spirl_pretrain_");
  ASSERT_TRUE(dir.ok());
  proto::PretrainConfig c = SmallConfig(WriteDataset(*dir, 10, 20), dir->File("run"), 10);
  c.mutable_model()->add_prior_obs_parts("camera");
  auto trainer = Pretrainer::Create(c, false);
  ASSERT_FALSE(trainer.ok());
  EXPECT_NE(trainer.status().message().find("camera"), std::string::npos)
      << trainer.status().ToString();
  EXPECT_NE(trainer.status().message().find("prior_obs_parts"), std::string::npos);
}

TEST(PretrainerTest, RejectsAHorizonLongerThanEveryEpisode) {
  auto dir = io::TempDirectory::Create("spirl_pretrain_");
  ASSERT_TRUE(dir.ok());
  proto::PretrainConfig c = SmallConfig(WriteDataset(*dir, 10, 8), dir->File("run"), 10);
  c.mutable_model()->set_horizon(12);
  auto trainer = Pretrainer::Create(c, false);
  ASSERT_FALSE(trainer.ok());
  EXPECT_NE(trainer.status().message().find("horizon"), std::string::npos)
      << trainer.status().ToString();
}

TEST(PretrainerTest, ReportsEveryBadFieldOfTheConfig) {
  auto dir = io::TempDirectory::Create("spirl_pretrain_");
  ASSERT_TRUE(dir.ok());
  proto::PretrainConfig c = SmallConfig(WriteDataset(*dir, 10, 20), dir->File("run"), 10);
  c.set_learning_rate(5.0f);
  c.set_batch_size(1);
  c.mutable_run()->set_log_level("loud");
  auto trainer = Pretrainer::Create(c, false);
  ASSERT_FALSE(trainer.ok());
  const std::string& m = trainer.status().message();
  EXPECT_NE(m.find("learning_rate"), std::string::npos) << m;
  EXPECT_NE(m.find("batch_size"), std::string::npos) << m;
  EXPECT_NE(m.find("run.log_level"), std::string::npos) << m;
}

TEST(PretrainerTest, MissingDatasetIsNotFound) {
  proto::PretrainConfig c = SmallConfig("/nonexistent/data.spirlds", "/tmp/unused", 10);
  auto trainer = Pretrainer::Create(c, false);
  ASSERT_FALSE(trainer.ok());
  EXPECT_EQ(trainer.status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace spirl::learner
