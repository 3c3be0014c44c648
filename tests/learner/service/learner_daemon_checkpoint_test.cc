// LearnerDaemon checkpoints and their counters: stored by name and exactly (beyond 2^24 and
// 2^32), a missing or malformed counter is an error naming it, and a checkpoint written
// before named counters (tests/data, counters in the float tensor "learner/counters" and
// optimiser steps in "<param>/step" tensors) still resumes with the same counters and state;
// the largest alpha so far resumes as stored (without it, as the current alpha).

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <string>

#include "common/io/counters.h"
#include "common/io/temp_dir.h"
#include "common/io/tensor_io.h"
#include "learner/service/learner_daemon.h"
#include "tests/learner/service/test_support.h"

namespace spirl::learner {
namespace {

using testing::FakeReplay;

// Written by the daemon before named counters, from TinyConfig(run, replay, 30): 4 updates on
// the fake replay's batches 0..3.
const std::string kLegacyCheckpoint =
    std::string(SPIRL_SOURCE_DIR) + "/tests/data/legacy_learner_checkpoint.spirlts";

std::string UniqueInproc(const std::string& name) {
  static std::atomic<int> counter{0};
  return "inproc://daemon-ckpt-test-" + name + "-" + std::to_string(counter.fetch_add(1));
}

// Flat SAC on the demo maze with tiny networks: no pretrained models needed.
proto::ServiceConfig TinyConfig(const std::string& run_dir, const std::string& replay,
                                uint64_t env_steps) {
  proto::ServiceConfig s;
  proto::TrainConfig* t = s.mutable_train();
  t->mutable_run()->set_run_dir(run_dir);
  t->mutable_run()->set_seed(2);
  t->mutable_run()->set_log_level("warn");
  t->mutable_env()->set_layout("demo");
  t->mutable_agent()->set_method(proto::FLAT_SAC);
  t->mutable_agent()->set_batch_size(4);
  t->mutable_agent()->add_critic_hidden(3);
  t->mutable_agent()->add_flat_policy_hidden(3);
  t->set_warmup_transitions(10);
  t->set_env_steps(env_steps);
  s.mutable_learner()->set_replay(replay);
  s.mutable_learner()->set_params_bind(UniqueInproc("params"));
  s.mutable_learner()->set_snapshot_bind(UniqueInproc("snapshot"));
  s.mutable_learner()->set_publish_every(2);
  s.mutable_learner()->set_checkpoint_every(3);
  s.mutable_learner()->set_prefetch(2);
  return s;
}

LearnerDaemonOptions Resume() {
  LearnerDaemonOptions o;
  o.resume = true;
  o.metrics_every = 2;
  return o;
}

std::string RunDirWith(const io::TempDirectory& dir, const std::string& name,
                       const proto::TensorSet& checkpoint) {
  const std::string run = dir.File(name);
  std::filesystem::create_directories(run);
  EXPECT_TRUE(io::SaveTensorSet(run + "/" + kLearnerCheckpointFile, checkpoint).ok());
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

// A fresh 4-update run's checkpoint (new format) and the counters the daemon held.
void RunAndCheckpoint(const io::TempDirectory& dir, proto::TensorSet* checkpoint,
                      std::map<std::string, int64_t>* counters) {
  FakeReplay replay({.bind = UniqueInproc("replay")});
  LearnerDaemonOptions o;
  o.metrics_every = 2;
  auto daemon = LearnerDaemon::Create(TinyConfig(dir.File("fresh"), replay.endpoint(), 30), o);
  ASSERT_TRUE(daemon.ok()) << daemon.status().ToString();
  auto r = (*daemon)->Run();
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->updates, 4);
  *counters = (*daemon)->CounterValues();
  auto set = io::LoadTensorSet(dir.File("fresh") + "/" + kLearnerCheckpointFile);
  ASSERT_TRUE(set.ok()) << set.status().ToString();
  *checkpoint = *set;
}

TEST(LearnerDaemonCheckpointTest, ALegacyCheckpointResumesWithTheSameCountersAndState) {
  auto legacy = io::LoadTensorSet(kLegacyCheckpoint);
  ASSERT_TRUE(legacy.ok()) << legacy.status().ToString();
  ASSERT_NE(FindTensor(*legacy, "learner/counters"), nullptr);  // it is an old-format file
  EXPECT_EQ(legacy->counters_size(), 0);
  auto dir = io::TempDirectory::Create("spirl_daemon_ckpt_");
  ASSERT_TRUE(dir.ok());
  const std::string run = RunDirWith(*dir, "legacy", *legacy);
  FakeReplay replay({.bind = UniqueInproc("replay"), .first_batch = 4});
  auto daemon = LearnerDaemon::Create(TinyConfig(run, replay.endpoint(), 50), Resume());
  ASSERT_TRUE(daemon.ok()) << daemon.status().ToString();
  EXPECT_EQ((*daemon)->updates(), 4);
  EXPECT_EQ((*daemon)->env_steps(), 30);
  // Above every version the old process could have published (2 more), then published.
  EXPECT_EQ((*daemon)->version(), 3u + 2u + 1u);
  EXPECT_EQ(FindTensor(*legacy, SacAgent::kAlphaPeakTensor), nullptr);
  EXPECT_EQ((*daemon)->agent().alpha_peak(), (*daemon)->agent().alpha());
  std::map<std::string, int64_t> counters = (*daemon)->CounterValues();
  EXPECT_EQ(counters["learner/env_step_offset"], 10);
  EXPECT_EQ(counters["learner/has_offset"], 1);
  for (const io::NamedTensor& t : (*daemon)->agent().CheckpointTensors()) {
    const proto::Tensor* stored = FindTensor(*legacy, t.name);
    ASSERT_NE(stored, nullptr) << t.name;
    ASSERT_EQ(stored->data_size(), t.value->size()) << t.name;
    for (int i = 0; i < stored->data_size(); ++i) {
      ASSERT_EQ(stored->data(i), t.value->data()[i]) << t.name << "[" << i << "]";
    }
  }
  const std::vector<io::NamedCounter> steps = (*daemon)->agent().CheckpointCounters();
  ASSERT_FALSE(steps.empty());
  for (const io::NamedCounter& c : steps) {
    const proto::Tensor* stored = FindTensor(*legacy, c.name);
    ASSERT_NE(stored, nullptr) << c.name;
    ASSERT_EQ(stored->data_size(), 2) << c.name;
    EXPECT_EQ(*c.value,
              (static_cast<int64_t>(stored->data(0)) << 24) + static_cast<int64_t>(stored->data(1)))
        << c.name;
    EXPECT_EQ(*c.value, 4) << c.name;  // one optimiser step per update
  }

  // It trains on (batches 4, 5), and its next checkpoint has the new form.
  auto r = (*daemon)->Run();
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->updates, 6);
  EXPECT_EQ(r->env_steps, 50);
  auto rewritten = io::LoadTensorSet(run + "/" + kLearnerCheckpointFile);
  ASSERT_TRUE(rewritten.ok());
  EXPECT_EQ(FindTensor(*rewritten, "learner/counters"), nullptr);
  for (const io::NamedCounter& c : steps) EXPECT_EQ(FindTensor(*rewritten, c.name), nullptr);
  auto updates = io::FindCounter(*rewritten, "learner/updates");
  ASSERT_TRUE(updates.ok()) << updates.status().ToString();
  EXPECT_EQ(*updates, 6);
}

TEST(LearnerDaemonCheckpointTest, CountersRoundTripByNameAndBeyond2To24And2To32Exactly) {
  auto dir = io::TempDirectory::Create("spirl_daemon_ckpt_");
  ASSERT_TRUE(dir.ok());
  proto::TensorSet checkpoint;
  std::map<std::string, int64_t> before;
  ASSERT_NO_FATAL_FAILURE(RunAndCheckpoint(*dir, &checkpoint, &before));
  EXPECT_EQ(FindTensor(checkpoint, "learner/counters"), nullptr);
  for (const proto::Tensor& t : checkpoint.tensors()) {
    EXPECT_FALSE(t.name().ends_with("/step")) << t.name();
  }
  ASSERT_EQ(static_cast<size_t>(checkpoint.counters_size()), before.size());
  for (const proto::Counter& c : checkpoint.counters()) {
    EXPECT_EQ(static_cast<int64_t>(c.value()), before[c.name()]) << c.name();
  }
  {
    FakeReplay replay({.bind = UniqueInproc("replay"), .hold = true});
    auto resumed =
        LearnerDaemon::Create(TinyConfig(dir->File("fresh"), replay.endpoint(), 30), Resume());
    ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
    std::map<std::string, int64_t> after = (*resumed)->CounterValues();
    EXPECT_EQ(after["learner/version"], before["learner/version"] + 3);  // as documented
    after["learner/version"] = before["learner/version"];
    EXPECT_EQ(after, before);
  }
  const int64_t above24 = (int64_t{1} << 24) + 1, above32 = (int64_t{1} << 32) + 5;
  FindCounter(&checkpoint, "learner/updates")->set_value(above32);
  FindCounter(&checkpoint, "learner/env_steps")->set_value(above24);
  FindCounter(&checkpoint, "learner/version")->set_value(uint64_t{1} << 40);
  const std::string run = RunDirWith(*dir, "large", checkpoint);
  FakeReplay replay({.bind = UniqueInproc("replay"), .hold = true});
  auto resumed = LearnerDaemon::Create(TinyConfig(run, replay.endpoint(), 30), Resume());
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  EXPECT_EQ((*resumed)->updates(), above32);
  EXPECT_EQ((*resumed)->env_steps(), above24);
  EXPECT_EQ((*resumed)->version(), (uint64_t{1} << 40) + 3);
}

TEST(LearnerDaemonCheckpointTest, TheLargestAlphaSoFarResumesAsStored) {
  auto dir = io::TempDirectory::Create("spirl_daemon_ckpt_");
  ASSERT_TRUE(dir.ok());
  proto::TensorSet checkpoint;
  std::map<std::string, int64_t> before;
  ASSERT_NO_FATAL_FAILURE(RunAndCheckpoint(*dir, &checkpoint, &before));
  ASSERT_NE(FindTensor(checkpoint, SacAgent::kAlphaPeakTensor), nullptr);
  // A peak above the current alpha (alpha rose, then fell) is what the Q bound must remember.
  for (proto::Tensor& t : *checkpoint.mutable_tensors()) {
    if (t.name() == SacAgent::kAlphaPeakTensor) t.set_data(0, 7.5f);
  }
  FakeReplay replay({.bind = UniqueInproc("replay"), .hold = true});
  auto resumed = LearnerDaemon::Create(
      TinyConfig(RunDirWith(*dir, "raised", checkpoint), replay.endpoint(), 30), Resume());
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  EXPECT_EQ((*resumed)->agent().alpha_peak(), 7.5);
}

TEST(LearnerDaemonCheckpointTest, AMissingOrMalformedCounterIsAnErrorNamingIt) {
  auto dir = io::TempDirectory::Create("spirl_daemon_ckpt_");
  ASSERT_TRUE(dir.ok());
  proto::TensorSet checkpoint;
  std::map<std::string, int64_t> before;
  ASSERT_NO_FATAL_FAILURE(RunAndCheckpoint(*dir, &checkpoint, &before));
  FakeReplay replay({.bind = UniqueInproc("replay"), .hold = true});
  auto expect_error = [&](const proto::TensorSet& set, const std::string& text) {
    const std::string run = RunDirWith(*dir, "bad", set);
    auto resumed = LearnerDaemon::Create(TinyConfig(run, replay.endpoint(), 30), Resume());
    ASSERT_FALSE(resumed.ok()) << text;
    EXPECT_NE(resumed.status().message().find(text), std::string::npos)
        << resumed.status().ToString();
  };
  proto::TensorSet missing = checkpoint;
  for (int i = 0; i < missing.counters_size(); ++i) {
    if (missing.counters(i).name() == "learner/env_step_offset") {
      missing.mutable_counters()->DeleteSubrange(i, 1);
    }
  }
  expect_error(missing, "\"learner/env_step_offset\": missing");
  proto::TensorSet flag = checkpoint;
  FindCounter(&flag, "learner/has_offset")->set_value(2);
  expect_error(flag, "\"learner/has_offset\" is 2, not 0 or 1");
  proto::TensorSet huge = checkpoint;
  FindCounter(&huge, "learner/version")->set_value(uint64_t{1} << 63);
  expect_error(huge, "\"learner/version\": value 9223372036854775808");
}

}  // namespace
}  // namespace spirl::learner
