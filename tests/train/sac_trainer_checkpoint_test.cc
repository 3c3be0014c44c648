// SacTrainer checkpoints and their counters: every counter is stored by name and exactly
// (values beyond 2^24 and 2^32 survive), a missing or malformed one is an error naming it,
// the largest alpha so far resumes as stored (the current alpha for a checkpoint without it),
// and a checkpoint written before named counters (tests/data, counters in the float tensor
// "trainer/counters" and optimiser steps in "<param>/step" tensors) still resumes with the
// same counters and state.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

#include "common/config/text_config.h"
#include "common/config/train_config.h"
#include "common/io/counters.h"
#include "common/io/temp_dir.h"
#include "common/io/tensor_io.h"
#include "train/sac_trainer.h"

namespace spirl::train {
namespace {

// Written by the trainer before named counters, from TinyConfig(run, 15): 15 env steps
// after 5 warm-up transitions (two 10-step episodes), with the replay.
const std::string kLegacyCheckpoint =
    std::string(SPIRL_SOURCE_DIR) + "/tests/data/legacy_sac_trainer_checkpoint.spirlts";

// Flat SAC on the demo maze with tiny networks: no pretrained models needed.
proto::TrainConfig TinyConfig(const std::string& run_dir, uint64_t env_steps) {
  proto::TrainConfig c;
  c.mutable_run()->set_run_dir(run_dir);
  c.mutable_run()->set_seed(3);
  c.mutable_run()->set_log_level("warn");
  c.mutable_env()->set_layout("demo");
  c.mutable_env()->set_episode_length(10);
  c.mutable_agent()->set_method(proto::FLAT_SAC);
  c.mutable_agent()->set_batch_size(4);
  c.mutable_agent()->add_critic_hidden(3);
  c.mutable_agent()->add_flat_policy_hidden(3);
  c.set_warmup_transitions(5);
  c.set_env_steps(env_steps);
  c.set_eval_every(10);
  c.set_eval_episodes(1);
  c.set_checkpoint_every(10);
  c.set_checkpoint_replay(true);
  c.set_replay_capacity(64);
  return c;
}

// A run directory holding `checkpoint` and the config a resume of TinyConfig compares with.
std::string RunDirWith(const io::TempDirectory& dir, const std::string& name,
                       const proto::TensorSet& checkpoint) {
  const std::string run = dir.File(name);
  std::filesystem::create_directories(run);
  proto::TrainConfig resolved = TinyConfig(run, 15);
  EXPECT_TRUE(config::ValidateTrainConfig(&resolved).ok());
  EXPECT_TRUE(config::SaveTextConfig(run + "/config.pbtxt", resolved).ok());
  EXPECT_TRUE(io::SaveTensorSet(run + "/checkpoint.spirlts", checkpoint).ok());
  return run;
}

const proto::Tensor* FindTensor(const proto::TensorSet& set, const std::string& name) {
  const int i = io::TensorIndex(set, name);
  return i < 0 ? nullptr : &set.tensors(i);
}

proto::Counter* FindCounter(proto::TensorSet* set, const std::string& name) {
  for (proto::Counter& c : *set->mutable_counters()) {
    if (c.name() == name) return &c;
  }
  return nullptr;
}

// A fresh 15-step run's checkpoint (new format) and the counters the trainer held.
void RunAndCheckpoint(const io::TempDirectory& dir, proto::TensorSet* checkpoint,
                      std::map<std::string, int64_t>* counters) {
  auto trainer = SacTrainer::Create(TinyConfig(dir.File("fresh"), 15));
  ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
  ASSERT_TRUE((*trainer)->Run().ok());
  *counters = (*trainer)->CounterValues();
  auto set = io::LoadTensorSet(dir.File("fresh/checkpoint.spirlts"));
  ASSERT_TRUE(set.ok()) << set.status().ToString();
  *checkpoint = *set;
}

TEST(SacTrainerCheckpointTest, ALegacyCheckpointResumesWithTheSameCountersAndState) {
  auto legacy = io::LoadTensorSet(kLegacyCheckpoint);
  ASSERT_TRUE(legacy.ok()) << legacy.status().ToString();
  ASSERT_NE(FindTensor(*legacy, "trainer/counters"), nullptr);  // it is an old-format file
  EXPECT_EQ(legacy->counters_size(), 0);
  auto dir = io::TempDirectory::Create("spirl_trainer_ckpt_");
  ASSERT_TRUE(dir.ok());
  const std::string run = RunDirWith(*dir, "legacy", *legacy);
  auto trainer = SacTrainer::Create(TinyConfig(run, 25), /*resume=*/true);
  ASSERT_TRUE(trainer.ok()) << trainer.status().ToString();
  EXPECT_EQ((*trainer)->env_steps(), 15);

  // The counters, by name, as the old trainer wrote them (its column order).
  std::map<std::string, int64_t> counters = (*trainer)->CounterValues();
  const std::map<std::string, int64_t> expected = {{"trainer/env_steps", 15},
                                                   {"trainer/total_steps", 20},
                                                   {"trainer/transitions", 20},
                                                   {"trainer/updates", 15},
                                                   {"trainer/episodes", 2},
                                                   {"trainer/next_eval", 30},
                                                   {"trainer/eval_round", 3},
                                                   {"trainer/next_checkpoint", 10},
                                                   {"replay/size", 20},
                                                   {"replay/inserted", 20},
                                                   {"trainer/window_updates", 0},
                                                   {"trainer/window_episodes", 0},
                                                   {"trainer/window_successes", 0}};
  for (const auto& [name, value] : expected) {
    ASSERT_TRUE(counters.contains(name)) << name;
    EXPECT_EQ(counters[name], value) << name;
  }
  // The agent: every tensor as stored, every optimiser step count as its legacy tensor.
  for (const io::NamedTensor& t : (*trainer)->agent().CheckpointTensors()) {
    const proto::Tensor* stored = FindTensor(*legacy, t.name);
    ASSERT_NE(stored, nullptr) << t.name;
    ASSERT_EQ(stored->data_size(), t.value->size()) << t.name;
    for (int i = 0; i < stored->data_size(); ++i) {
      ASSERT_EQ(stored->data(i), t.value->data()[i]) << t.name << "[" << i << "]";
    }
  }
  const std::vector<io::NamedCounter> steps = (*trainer)->agent().CheckpointCounters();
  ASSERT_FALSE(steps.empty());
  for (const io::NamedCounter& c : steps) {
    const proto::Tensor* stored = FindTensor(*legacy, c.name);
    ASSERT_NE(stored, nullptr) << c.name;
    ASSERT_EQ(stored->data_size(), 2) << c.name;
    EXPECT_EQ(*c.value,
              (static_cast<int64_t>(stored->data(0)) << 24) + static_cast<int64_t>(stored->data(1)))
        << c.name;
    EXPECT_EQ(counters[c.name], *c.value) << c.name;
    EXPECT_EQ(*c.value, 15) << c.name;  // one optimiser step per update
  }

  // It trains on, and its next checkpoint has the new form.
  ASSERT_TRUE((*trainer)->Run().ok());
  EXPECT_EQ((*trainer)->env_steps(), 25);
  auto rewritten = io::LoadTensorSet(run + "/checkpoint.spirlts");
  ASSERT_TRUE(rewritten.ok());
  EXPECT_EQ(FindTensor(*rewritten, "trainer/counters"), nullptr);
  for (const io::NamedCounter& c : steps) EXPECT_EQ(FindTensor(*rewritten, c.name), nullptr);
  auto env_steps = io::FindCounter(*rewritten, "trainer/env_steps");
  ASSERT_TRUE(env_steps.ok()) << env_steps.status().ToString();
  EXPECT_EQ(*env_steps, 25);
}

TEST(SacTrainerCheckpointTest, CheckpointsStoreEveryCounterByNameAndResumeWithThem) {
  auto dir = io::TempDirectory::Create("spirl_trainer_ckpt_");
  ASSERT_TRUE(dir.ok());
  proto::TensorSet checkpoint;
  std::map<std::string, int64_t> before;
  ASSERT_NO_FATAL_FAILURE(RunAndCheckpoint(*dir, &checkpoint, &before));
  EXPECT_EQ(FindTensor(checkpoint, "trainer/counters"), nullptr);
  for (const proto::Tensor& t : checkpoint.tensors()) {
    EXPECT_FALSE(t.name().ends_with("/step")) << t.name();
  }
  ASSERT_EQ(static_cast<size_t>(checkpoint.counters_size()), before.size());
  for (const proto::Counter& c : checkpoint.counters()) {
    EXPECT_EQ(static_cast<int64_t>(c.value()), before[c.name()]) << c.name();
  }
  EXPECT_EQ(before["trainer/env_steps"], 15);
  EXPECT_EQ(before["replay/size"], 20);

  auto resumed = SacTrainer::Create(TinyConfig(dir->File("fresh"), 15), /*resume=*/true);
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  EXPECT_EQ((*resumed)->CounterValues(), before);
}

TEST(SacTrainerCheckpointTest, TheLargestAlphaSoFarResumesAsStored) {
  auto dir = io::TempDirectory::Create("spirl_trainer_ckpt_");
  ASSERT_TRUE(dir.ok());
  proto::TensorSet checkpoint;
  std::map<std::string, int64_t> before;
  ASSERT_NO_FATAL_FAILURE(RunAndCheckpoint(*dir, &checkpoint, &before));
  const proto::Tensor* stored = FindTensor(checkpoint, learner::SacAgent::kAlphaPeakTensor);
  ASSERT_NE(stored, nullptr);
  ASSERT_EQ(stored->data_size(), 1);
  {
    auto resumed =
        SacTrainer::Create(TinyConfig(RunDirWith(*dir, "as_written", checkpoint), 15), true);
    ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
    // As stored (a float; the current alpha, a double, may round above it by an ulp).
    EXPECT_NEAR((*resumed)->agent().alpha_peak(), stored->data(0), 1e-6 * stored->data(0));
    EXPECT_GE((*resumed)->agent().alpha_peak(), (*resumed)->agent().alpha());
  }
  // A peak above the current alpha (alpha rose, then fell) is what the bound must remember.
  proto::TensorSet raised = checkpoint;
  for (proto::Tensor& t : *raised.mutable_tensors()) {
    if (t.name() == learner::SacAgent::kAlphaPeakTensor) t.set_data(0, 7.5f);
  }
  {
    auto resumed = SacTrainer::Create(TinyConfig(RunDirWith(*dir, "raised", raised), 15), true);
    ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
    EXPECT_EQ((*resumed)->agent().alpha_peak(), 7.5);
  }
  // A checkpoint from before the peak was stored resumes with the current alpha.
  proto::TensorSet without;
  without.CopyFrom(checkpoint);
  without.clear_tensors();
  for (const proto::Tensor& t : checkpoint.tensors()) {
    if (t.name() != learner::SacAgent::kAlphaPeakTensor) *without.add_tensors() = t;
  }
  {
    auto resumed = SacTrainer::Create(TinyConfig(RunDirWith(*dir, "without", without), 15), true);
    ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
    EXPECT_EQ((*resumed)->agent().alpha_peak(), (*resumed)->agent().alpha());
  }
}

TEST(SacTrainerCheckpointTest, CountersBeyond2To24And2To32SurviveExactly) {
  auto dir = io::TempDirectory::Create("spirl_trainer_ckpt_");
  ASSERT_TRUE(dir.ok());
  proto::TensorSet checkpoint;
  std::map<std::string, int64_t> before;
  ASSERT_NO_FATAL_FAILURE(RunAndCheckpoint(*dir, &checkpoint, &before));
  const int64_t above24 = (int64_t{1} << 24) + 1, above32 = (int64_t{1} << 32) + 7;
  FindCounter(&checkpoint, "trainer/eval_round")->set_value(above32);
  FindCounter(&checkpoint, "trainer/next_checkpoint")->set_value(above24);
  FindCounter(&checkpoint, "optimizer/critic/critic0/linear0/weight/step")->set_value(above32 + 1);
  const std::string run = RunDirWith(*dir, "large", checkpoint);
  auto resumed = SacTrainer::Create(TinyConfig(run, 15), /*resume=*/true);
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  std::map<std::string, int64_t> after = (*resumed)->CounterValues();
  EXPECT_EQ(after["trainer/eval_round"], above32);
  EXPECT_EQ(after["trainer/next_checkpoint"], above24);
  EXPECT_EQ(after["optimizer/critic/critic0/linear0/weight/step"], above32 + 1);
}

TEST(SacTrainerCheckpointTest, AMissingOrMalformedCounterIsAnErrorNamingIt) {
  auto dir = io::TempDirectory::Create("spirl_trainer_ckpt_");
  ASSERT_TRUE(dir.ok());
  proto::TensorSet checkpoint;
  std::map<std::string, int64_t> before;
  ASSERT_NO_FATAL_FAILURE(RunAndCheckpoint(*dir, &checkpoint, &before));
  for (const std::string& name : {std::string("trainer/episodes"), std::string("replay/size")}) {
    proto::TensorSet missing = checkpoint;
    for (int i = 0; i < missing.counters_size(); ++i) {
      if (missing.counters(i).name() == name) missing.mutable_counters()->DeleteSubrange(i, 1);
    }
    const std::string run = RunDirWith(*dir, "missing", missing);
    auto resumed = SacTrainer::Create(TinyConfig(run, 15), /*resume=*/true);
    ASSERT_FALSE(resumed.ok()) << name;
    EXPECT_NE(resumed.status().message().find("\"" + name + "\": missing"), std::string::npos)
        << resumed.status().ToString();
  }
  proto::TensorSet malformed = checkpoint;
  FindCounter(&malformed, "trainer/updates")->set_value(uint64_t{1} << 63);
  const std::string run = RunDirWith(*dir, "malformed", malformed);
  auto resumed = SacTrainer::Create(TinyConfig(run, 15), /*resume=*/true);
  ASSERT_FALSE(resumed.ok());
  EXPECT_NE(resumed.status().message().find("trainer/updates"), std::string::npos)
      << resumed.status().ToString();
}

}  // namespace
}  // namespace spirl::train
