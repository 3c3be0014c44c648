// The distributed service as real processes on 2 cores, over tcp loopback on ports the OS
// picks: replay + learner + actor exchange transitions and parameters, the learner's updates
// follow the rate limiter's ratio, and kill -9 of any daemon loses at most what its
// checkpoint interval allows and duplicates nothing.

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <set>

#include "replay/server/replay_checkpoint.h"
#include "tests/integration/service_cluster.h"

namespace spirl::integration {
namespace {

class ServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto dir = io::TempDirectory::Create("spirl_service_");
    ASSERT_TRUE(dir.ok());
    shared_ = new io::TempDirectory(std::move(dir).value());
    MakeSkillModel(*shared_);
  }
  static void TearDownTestSuite() { delete shared_; }

  void SetUp() override {
    auto dir = io::TempDirectory::Create("spirl_run_");
    ASSERT_TRUE(dir.ok());
    run_.emplace(std::move(dir).value());
    config_ = SmallServiceConfig(run_->File("run"), shared_->File("skills"));
    const Status valid = config::ValidateServiceConfig(&config_);  // the defaults the daemons use
    ASSERT_TRUE(valid.ok()) << valid.ToString();
    config_path_ = run_->File("service.pbtxt");
    WriteConfig(config_path_, config_);
  }

  std::string Log(const std::string& name) const { return run_->File(name + ".log"); }

  RunningDaemon StartReplay(const std::string& bind = "tcp://127.0.0.1:*") {
    return StartDaemon({"replay", config_path_, "--bind", bind}, Log("replay"),
                       run_->File("replay.endpoints"));
  }
  RunningDaemon StartLearner(const std::string& replay, bool resume = false,
                             const std::string& params = "tcp://127.0.0.1:*",
                             const std::string& snapshot = "tcp://127.0.0.1:*") {
    std::vector<std::string> args{"learner",       config_path_, "--replay",        replay,
                                  "--params-bind", params,       "--snapshot-bind", snapshot};
    if (resume) args.push_back("--resume");
    return StartDaemon(args, Log("learner"), run_->File("learner.endpoints"));
  }
  RunningDaemon StartActor(int id, const std::string& replay, const proto::Endpoints& learner) {
    return StartDaemon({"actor", config_path_, "--id", std::to_string(id), "--replay", replay,
                        "--params", learner.params(), "--snapshot", learner.snapshot()},
                       Log("actor-" + std::to_string(id)));
  }

  // Waits until the replay's stats satisfy `condition`; returns the last stats seen.
  proto::Stats WaitForStats(StatsClient& stats,
                            const std::function<bool(const proto::Stats&)>& condition,
                            milliseconds timeout, const std::string& what) {
    proto::Stats last;
    const bool held = WaitUntil(
        [&] {
          auto s = stats.Get();
          if (s) last = *s;
          return s && condition(*s);
        },
        timeout);
    EXPECT_TRUE(held) << "timed out waiting for " << what
                      << "; last stats: " << last.ShortDebugString();
    return last;
  }

  // Every stored transition is distinct (a duplicated resend would be a byte-equal copy).
  void ExpectNoDuplicateTransitions(const std::string& checkpoint, int64_t* items = nullptr) {
    auto loaded = replay::ReadReplayCheckpoint(checkpoint);
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    ASSERT_TRUE(loaded->has_value()) << "no replay checkpoint at " << checkpoint;
    std::set<std::string> seen;
    for (const auto& item : (*loaded)->table.items) {
      EXPECT_TRUE(seen.insert(*item.payload).second)
          << "duplicated transition under key " << item.key;
    }
    if (items != nullptr) *items = static_cast<int64_t>((*loaded)->table.items.size());
  }

  std::string ReplayCheckpointFile() const {
    return config_.train().run().run_dir() + "/replay/" + replay::kReplayCheckpointFile;
  }

  static io::TempDirectory* shared_;
  std::optional<io::TempDirectory> run_;
  proto::ServiceConfig config_;
  std::string config_path_;
};
io::TempDirectory* ServiceTest::shared_ = nullptr;

TEST_F(ServiceTest, TransitionsFlowParametersReachTheActorAndUpdatesFollowTheRatio) {
  RunningDaemon replay = StartReplay();
  ASSERT_FALSE(replay.endpoints.replay().empty());
  RunningDaemon learner = StartLearner(replay.endpoints.replay());
  ASSERT_FALSE(learner.endpoints.params().empty());
  RunningDaemon actor = StartActor(0, replay.endpoints.replay(), learner.endpoints);
  StatsClient stats(replay.endpoints.replay());

  const double spi =
      config_.replay().samples_per_insert();  // = batch size: one update per transition
  const uint64_t warmup = config_.train().warmup_transitions();
  // Past warm-up, with updates running and the actor acting with a policy the learner published.
  proto::Stats s = WaitForStats(
      stats,
      [&](const proto::Stats& st) {
        return st.inserted_transitions() > warmup + 300 && st.sampled_transitions() > 0 &&
               st.newest_policy_version() >= 3;
      },
      milliseconds(120000), "transitions, samples and new policy versions");
  EXPECT_GT(s.size(), warmup);
  // Versions keep increasing.
  const uint64_t version = s.newest_policy_version();
  proto::Stats later = WaitForStats(
      stats, [&](const proto::Stats& st) { return st.newest_policy_version() > version; },
      milliseconds(60000), "a newer policy version");
  // The rate limiter's rule: samples <= spi * (inserts - min_size) + spi * min_size + error_buffer.
  const double allowed =
      spi * static_cast<double>(later.inserted_transitions()) + config_.replay().error_buffer();
  EXPECT_LE(static_cast<double>(later.sampled_transitions()), allowed);
  // ... and the learner is not starved: it keeps up to within a few batches of the ratio.
  const double expected = spi * static_cast<double>(later.inserted_transitions() - warmup);
  EXPECT_GE(static_cast<double>(later.sampled_transitions()),
            expected - 4 * config_.replay().error_buffer())
      << later.ShortDebugString();
  EXPECT_EQ(later.rejected_size(), 0) << later.ShortDebugString();

  actor.process->Stop(milliseconds(20000));
  learner.process->Stop(milliseconds(20000));
  ExitInfo replay_exit = replay.process->Stop(milliseconds(20000));
  EXPECT_TRUE(replay_exit.ok()) << replay_exit.ToString();
}

TEST_F(ServiceTest, KilledActorIsRestartedAndNothingIsDuplicated) {
  RunningDaemon replay = StartReplay();
  RunningDaemon learner = StartLearner(replay.endpoints.replay());
  RunningDaemon actor = StartActor(0, replay.endpoints.replay(), learner.endpoints);
  StatsClient stats(replay.endpoints.replay());
  proto::Stats before = WaitForStats(
      stats, [&](const proto::Stats& st) { return st.inserted_transitions() > 400; },
      milliseconds(120000), "the actor's first transitions");
  actor.process->Signal(SIGKILL);
  ASSERT_TRUE(actor.process->Wait(milliseconds(10000)).has_value());
  const uint64_t at_kill = stats.Get()->inserted_transitions();
  // The same actor id comes back and continues its sequence numbers.
  RunningDaemon again = StartActor(0, replay.endpoints.replay(), learner.endpoints);
  proto::Stats after = WaitForStats(
      stats, [&](const proto::Stats& st) { return st.inserted_transitions() > at_kill + 200; },
      milliseconds(120000), "transitions from the restarted actor");
  EXPECT_EQ(after.rejected().count("sequence_gap"), 0u) << after.ShortDebugString();
  EXPECT_GE(before.inserted_transitions(), 1u);

  again.process->Stop(milliseconds(20000));
  learner.process->Stop(milliseconds(20000));
  ASSERT_TRUE(replay.process->Stop(milliseconds(20000)).ok());
  int64_t items = 0;
  ExpectNoDuplicateTransitions(ReplayCheckpointFile(), &items);
  EXPECT_GE(items, static_cast<int64_t>(at_kill + 200));
}

TEST_F(ServiceTest, KilledLearnerResumesItsCountersAndVersions) {
  RunningDaemon replay = StartReplay();
  RunningDaemon learner = StartLearner(replay.endpoints.replay());
  RunningDaemon actor = StartActor(0, replay.endpoints.replay(), learner.endpoints);
  StatsClient stats(replay.endpoints.replay());
  const std::string checkpoint = config_.train().run().run_dir() + "/learner_checkpoint.spirlts";
  // Two learner checkpoints' worth of updates (checkpoint_every = 50 updates of 32 samples).
  proto::Stats before = WaitForStats(
      stats,
      [&](const proto::Stats& st) {
        return st.sampled_transitions() > 3 * 50 * 32 && std::filesystem::exists(checkpoint);
      },
      milliseconds(180000), "learner checkpoints");
  auto before_kill = CurrentSnapshot(learner.endpoints.snapshot());
  ASSERT_TRUE(before_kill.has_value());
  learner.process->Signal(SIGKILL);
  ASSERT_TRUE(learner.process->Wait(milliseconds(10000)).has_value());
  const uint64_t version_at_kill =
      std::max(stats.Get()->newest_policy_version(), before_kill->version());

  RunningDaemon resumed = StartLearner(replay.endpoints.replay(), /*resume=*/true,
                                       learner.endpoints.params(), learner.endpoints.snapshot());
  ASSERT_FALSE(resumed.endpoints.params().empty());
  // The first snapshot it serves continues the counters from its checkpoint and is newer
  // than anything published before the kill (actors drop versions they have seen).
  auto first = CurrentSnapshot(resumed.endpoints.snapshot());
  ASSERT_TRUE(first.has_value());
  EXPECT_GT(first->version(), version_at_kill);
  EXPECT_GE(first->updates(), 50u);  // at least the first checkpoint's updates
  EXPECT_LE(first->updates(), before_kill->updates() + 50);
  // The actor keeps its sockets: it gets parameters from the resumed learner, whose versions
  // continue past every version published before the kill.
  WaitForStats(
      stats,
      [&](const proto::Stats& st) { return st.newest_policy_version() > version_at_kill + 2; },
      milliseconds(120000), "versions from the resumed learner");
  const proto::Stats after = *stats.Get();
  EXPECT_GT(after.sampled_transitions(), before.sampled_transitions());

  actor.process->Stop(milliseconds(20000));
  ExitInfo learner_exit = resumed.process->Stop(milliseconds(20000));
  EXPECT_TRUE(learner_exit.ok()) << learner_exit.ToString();
  replay.process->Stop(milliseconds(20000));
}

TEST_F(ServiceTest, KilledReplayRestoresItsCheckpointAndActorsResendTheRest) {
  RunningDaemon replay = StartReplay();
  const std::string endpoint = replay.endpoints.replay();
  RunningDaemon learner = StartLearner(endpoint);
  RunningDaemon actor = StartActor(0, endpoint, learner.endpoints);
  StatsClient stats(endpoint);
  proto::Stats before = WaitForStats(
      stats,
      [&](const proto::Stats& st) {
        return st.inserted_transitions() > 600 && st.checkpoints() >= 2;
      },
      milliseconds(120000), "transitions and replay checkpoints");
  replay.process->Signal(SIGKILL);
  ASSERT_TRUE(replay.process->Wait(milliseconds(10000)).has_value());

  // Same port: the actor and learner reconnect on their own.
  RunningDaemon restarted = StartReplay(endpoint);
  ASSERT_EQ(restarted.endpoints.replay(), endpoint);
  StatsClient stats_again(endpoint);
  proto::Stats restored = *stats_again.Get();
  EXPECT_GE(restored.inserted_transitions(), before.last_checkpoint_inserts());
  // The actor resends what the restored table lacks, then keeps producing.
  proto::Stats after = WaitForStats(
      stats_again,
      [&](const proto::Stats& st) {
        return st.inserted_transitions() > before.inserted_transitions() + 100;
      },
      milliseconds(120000), "resent and new transitions");

  actor.process->Stop(milliseconds(20000));
  learner.process->Stop(milliseconds(20000));
  ASSERT_TRUE(restarted.process->Stop(milliseconds(20000)).ok());
  int64_t items = 0;
  ExpectNoDuplicateTransitions(ReplayCheckpointFile(), &items);
  // Nothing acknowledged before the kill was lost: the resend window covered the gap.
  EXPECT_GE(items, static_cast<int64_t>(before.inserted_transitions()));
  EXPECT_GE(after.inserted_transitions(), before.inserted_transitions());
}

}  // namespace
}  // namespace spirl::integration
