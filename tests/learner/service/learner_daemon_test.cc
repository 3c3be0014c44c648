// LearnerDaemon against a fake replay over real sockets: it serves version 1 before the
// first update, trains to the env-step budget (env steps after warm-up), publishes,
// checkpoints and writes its files; --resume continues counters and version, refuses another
// config, and continues the same updates as an uninterrupted run given the same batches.

#include "learner/service/learner_daemon.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>

#include "common/config/config_errors.h"
#include "common/config/service_config.h"
#include "common/io/temp_dir.h"
#include "common/model/skill_model_config.h"
#include "common/model/skill_model_io.h"
#include "common/net/endpoint_file.h"
#include "common/net/protocol.h"
#include "env_spec/maze_env_config.h"
#include "replay/server/replay_server.h"
#include "tests/learner/service/test_support.h"

namespace spirl::learner {
namespace {

using testing::FakeReplay;
using testing::FakeReplayOptions;
using testing::WaitUntil;

std::string UniqueInproc(const std::string& name) {
  static std::atomic<int> counter{0};
  return "inproc://daemon-test-" + name + "-" + std::to_string(counter.fetch_add(1));
}

// A random-initialised small skill model for the demo maze, saved like `spirl pretrain` does.
class LearnerDaemonTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto dir = io::TempDirectory::Create("spirl_learner_daemon_");
    ASSERT_TRUE(dir.ok());
    dir_ = new io::TempDirectory(std::move(dir).value());
    Status saved = testing::SaveSmallSkillModel(dir_->File("skills"));
    ASSERT_TRUE(saved.ok()) << saved.ToString();
  }
  static void TearDownTestSuite() { delete dir_; }

  static proto::ServiceConfig Config(const std::string& run, const std::string& replay,
                                     uint64_t env_steps) {
    proto::ServiceConfig s;
    proto::TrainConfig* t = s.mutable_train();
    t->set_skill_model(dir_->File("skills"));
    t->mutable_run()->set_run_dir(dir_->File(run));
    t->mutable_run()->set_seed(1);
    t->mutable_run()->set_log_level("warn");
    t->mutable_env()->set_layout("demo");
    t->mutable_agent()->set_batch_size(8);
    t->mutable_agent()->add_critic_hidden(16);
    t->mutable_agent()->add_critic_hidden(16);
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
  static LearnerDaemonOptions Options(bool resume = false) {
    LearnerDaemonOptions o;
    o.resume = resume;
    o.metrics_every = 2;
    return o;
  }
  // Every tensor and counter of the agent's checkpoint, by name.
  static void ExpectSameAgent(SacAgent& a, SacAgent& b) {
    std::vector<io::NamedTensor> x = a.CheckpointTensors(), y = b.CheckpointTensors();
    ASSERT_EQ(x.size(), y.size());
    for (size_t i = 0; i < x.size(); ++i) {
      ASSERT_EQ(x[i].name, y[i].name);
      EXPECT_EQ(*x[i].value, *y[i].value) << x[i].name;
    }
    std::vector<io::NamedCounter> cx = a.CheckpointCounters(), cy = b.CheckpointCounters();
    ASSERT_EQ(cx.size(), cy.size());
    for (size_t i = 0; i < cx.size(); ++i) {
      ASSERT_EQ(cx[i].name, cy[i].name);
      EXPECT_EQ(*cx[i].value, *cy[i].value) << cx[i].name;
    }
  }

  static io::TempDirectory* dir_;
};
io::TempDirectory* LearnerDaemonTest::dir_ = nullptr;

int CountLines(const std::string& path) {
  std::ifstream in(path);
  int n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

TEST_F(LearnerDaemonTest, ServesThePriorInitialisedPolicyAsVersionOneBeforeAnyUpdate) {
  FakeReplay fake({.bind = UniqueInproc("replay"), .hold = true});  // no batches at all
  LearnerDaemonOptions o = Options();
  o.endpoint_file = dir_->File("v1_endpoints.pbtxt");
  auto daemon = LearnerDaemon::Create(Config("v1", fake.endpoint(), 100), o);
  ASSERT_TRUE(daemon.ok()) << daemon.status().ToString();
  auto endpoints = net::WaitForEndpointFile(o.endpoint_file, std::chrono::seconds(1));
  ASSERT_TRUE(endpoints.ok()) << endpoints.status().ToString();
  EXPECT_EQ(endpoints->snapshot(), (*daemon)->snapshot_endpoint());
  EXPECT_EQ(endpoints->params(), (*daemon)->params_endpoint());
  // Run waits for the replay; stop it once an actor's request was answered.
  std::atomic<bool> stop{false};
  std::optional<proto::Message> reply;
  std::thread actor([&] {
    net::Socket dealer(zmq::socket_type::dealer);
    EXPECT_TRUE(dealer.Connect(endpoints->snapshot()).ok());
    proto::Message request;
    request.mutable_snapshot_request()->set_have_version(0);
    EXPECT_TRUE(dealer.Send(request).ok());
    if (auto r = dealer.Receive(std::chrono::seconds(10)); r && r->status.ok()) reply = r->message;
    stop.store(true);
  });
  auto result = (*daemon)->Run(&stop);
  actor.join();
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_FALSE(result->budget_reached);
  ASSERT_TRUE(reply && reply->has_snapshot());
  EXPECT_EQ(reply->snapshot().version(), 1u);
  EXPECT_EQ(reply->snapshot().updates(), 0u);
  EXPECT_GT(reply->snapshot().policy().tensors_size(), 0);
  EXPECT_EQ((*daemon)->updates(), 0);
  EXPECT_EQ(fake.hellos(), 1);
  EXPECT_EQ(fake.last_hello().role(), proto::LEARNER);
  EXPECT_EQ(fake.last_hello().env().action_dim(), 2u);
  EXPECT_EQ(fake.last_hello().env().horizon(), 3u);
}

TEST_F(LearnerDaemonTest, TrainsToTheBudgetPublishingCheckpointingAndWritingItsFiles) {
  FakeReplay fake({.bind = UniqueInproc("replay")});
  // Batch i reports (i + 1) * 10 inserted env steps; the first update's 10 are warm-up, so
  // after update k the learner has seen 10 (k - 1): a budget of 50 takes 6 updates.
  auto daemon = LearnerDaemon::Create(Config("budget", fake.endpoint(), 50), Options());
  ASSERT_TRUE(daemon.ok()) << daemon.status().ToString();
  auto result = (*daemon)->Run();
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_TRUE(result->budget_reached);
  EXPECT_EQ(result->updates, 6);
  EXPECT_EQ(result->env_steps, 50);
  EXPECT_EQ(result->version, 4u);  // 1 + publishes at updates 2, 4, 6
  const std::string run = dir_->File("budget");
  EXPECT_TRUE(std::filesystem::exists(run + "/" + kLearnerCheckpointFile));
  EXPECT_TRUE(std::filesystem::exists(run + "/" + kAgentFile));
  EXPECT_EQ(CountLines(run + "/" + kLearnerMetricsFile), 1 + 3);  // header + rows at 2, 4, 6
  std::ifstream csv(run + "/" + kLearnerMetricsFile);
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "env_steps,updates,q,critic_loss,kl,alpha,updates_per_s,env_steps_per_s,staleness,"
            "table_size,policy_version,q_min,q_max,kl_std,q_out_of_bounds_updates");
}

TEST_F(LearnerDaemonTest, ResumeContinuesCountersVersionAndTheUninterruptedUpdates) {
  // Straight: 8 updates on batches 0..7.
  FakeReplay straight_replay({.bind = UniqueInproc("replay")});
  auto straight =
      LearnerDaemon::Create(Config("straight", straight_replay.endpoint(), 70), Options());
  ASSERT_TRUE(straight.ok()) << straight.status().ToString();
  ASSERT_TRUE((*straight)->Run().ok());
  ASSERT_EQ((*straight)->updates(), 8);
  // Interrupted after 4 updates (batches 0..3), then resumed on batches 4..7.
  uint64_t first_version = 0;
  {
    FakeReplay replay({.bind = UniqueInproc("replay")});
    auto first = LearnerDaemon::Create(Config("resumed", replay.endpoint(), 30), Options());
    ASSERT_TRUE(first.ok());
    auto r = (*first)->Run();
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ASSERT_EQ(r->updates, 4);
    first_version = r->version;
  }
  FakeReplay replay({.bind = UniqueInproc("replay"), .first_batch = 4});
  proto::ServiceConfig changed = Config("resumed", replay.endpoint(), 70);
  changed.mutable_train()->mutable_agent()->set_tau(0.5f);
  auto refused = LearnerDaemon::Create(changed, Options(/*resume=*/true));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kFailedPrecondition)
      << refused.status().ToString();
  auto resumed =
      LearnerDaemon::Create(Config("resumed", replay.endpoint(), 70), Options(/*resume=*/true));
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  EXPECT_EQ((*resumed)->updates(), 4);
  EXPECT_EQ((*resumed)->env_steps(), 30);
  // The restored policy, above every version the first process could have published after
  // its last checkpoint (checkpoint_every 3 / publish_every 2 -> 2 more).
  EXPECT_EQ((*resumed)->version(), first_version + 2 + 1);
  auto r = (*resumed)->Run();
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->updates, 8);
  EXPECT_EQ(r->env_steps, 70);
  ExpectSameAgent((*straight)->agent(), (*resumed)->agent());
  // Metrics read as one run: rows at updates 2, 4 (first run), 6, 8 (resumed).
  EXPECT_EQ(CountLines(dir_->File("resumed") + "/" + kLearnerMetricsFile), 1 + 4);
}

TEST_F(LearnerDaemonTest, ResumeWithoutACheckpointIsNotFound) {
  FakeReplay replay({.bind = UniqueInproc("replay")});
  auto d =
      LearnerDaemon::Create(Config("nothing", replay.endpoint(), 70), Options(/*resume=*/true));
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().code(), StatusCode::kNotFound) << d.status().ToString();
}

TEST_F(LearnerDaemonTest, ARefusingReplayEndsTheRunWithItsReason) {
  FakeReplay replay({.bind = UniqueInproc("replay"), .refuse_reason = "env differs"});
  auto d = LearnerDaemon::Create(Config("refused", replay.endpoint(), 70), Options());
  ASSERT_TRUE(d.ok());
  auto r = (*d)->Run();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("env differs"), std::string::npos) << r.status().ToString();
}

// One synthetic actor: inserts batches of 10 transitions (3 env steps each) into the replay,
// keeping at most `credits` unacknowledged, until stopped.
class SyntheticActor {
 public:
  SyntheticActor(const std::string& replay, const proto::EnvSpec& env,
                 const std::string& fingerprint)
      : thread_([this, replay, env, fingerprint] { Run(replay, env, fingerprint); }) {}
  ~SyntheticActor() {
    stop_.store(true);
    thread_.join();
  }
  uint64_t acked() const { return acked_.load(); }

 private:
  void Run(const std::string& replay, const proto::EnvSpec& env, const std::string& fingerprint) {
    net::Socket dealer(zmq::socket_type::dealer);
    EXPECT_TRUE(dealer.Connect(replay).ok());
    EXPECT_TRUE(dealer.Send(net::MakeHello(proto::ACTOR, "actor-0", env, fingerprint)).ok());
    uint32_t credits = 0;
    uint64_t sent = 0;
    nn::Rng rng(5);
    while (!stop_.load()) {
      while (credits > 0 && sent < acked_.load() + credits) {
        proto::Message m;
        proto::InsertBatch* b = m.mutable_insert();
        b->set_client_id("actor-0");
        b->set_sequence(++sent);
        b->set_count(10);
        for (uint32_t k = 0; k < 10 * env.obs_dim(); ++k)
          b->add_obs(static_cast<float>(rng.Normal()));
        for (uint32_t k = 0; k < 10 * env.action_dim(); ++k)
          b->add_action(rng.Uniform(-1.5f, 1.5f));
        for (uint32_t k = 0; k < 10 * env.obs_dim(); ++k)
          b->add_next_obs(static_cast<float>(rng.Normal()));
        for (int k = 0; k < 10; ++k) {
          b->add_reward(rng.Uniform(0, 1));
          b->add_done(0.0f);
          b->add_env_steps(3);
          b->add_policy_version(1);
        }
        EXPECT_TRUE(dealer.Send(m).ok());
      }
      auto r = dealer.Receive(std::chrono::milliseconds(5));
      if (!r || !r->status.ok()) continue;
      if (r->message.has_hello_reply()) {
        EXPECT_TRUE(r->message.hello_reply().accepted()) << r->message.hello_reply().reason();
        credits = r->message.hello_reply().credits();
      } else if (r->message.has_insert_ack()) {
        acked_.store(std::max(acked_.load(), r->message.insert_ack().sequence()));
      } else if (r->message.has_error()) {
        ADD_FAILURE() << "replay error to the actor: " << r->message.error().reason();
      }
    }
  }
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> acked_{0};
  std::thread thread_;
};

TEST_F(LearnerDaemonTest, TrainsAgainstTheRealReplayServerFedByAnActor) {
  proto::ServiceConfig config = Config("real", "", 90);
  config.mutable_replay()->set_bind(UniqueInproc("real-replay"));
  replay::ReplayServerOptions replay_options;
  replay_options.checkpoints = false;
  replay_options.seed = 3;
  replay_options.run_dir = dir_->File("real_replay");
  proto::ServiceConfig validated = config;
  ASSERT_TRUE(config::ValidateServiceConfig(&validated).ok());
  auto server = replay::ReplayServer::Create(validated, replay_options);
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  auto endpoint = (*server)->Start();
  ASSERT_TRUE(endpoint.ok()) << endpoint.status().ToString();
  config.mutable_learner()->set_replay(*endpoint);
  auto daemon = LearnerDaemon::Create(config, Options());
  ASSERT_TRUE(daemon.ok()) << daemon.status().ToString();
  auto result = [&] {
    SyntheticActor actor(*endpoint, (*daemon)->env_spec(), config::ConfigFingerprint(validated));
    return (*daemon)->Run();
  }();
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_TRUE(result->budget_reached);
  EXPECT_GE(result->env_steps, 90);
  EXPECT_GT(result->updates, 0);
  EXPECT_EQ(result->version,
            static_cast<uint64_t>(1 + (result->updates + 1) / 2));  // publish_every 2, final
  const proto::Stats stats = (*server)->GetStats();
  EXPECT_EQ(stats.rejected_size(), 0) << stats.ShortDebugString();
  EXPECT_GE(stats.sampled_transitions(), static_cast<uint64_t>(result->updates) * 8);
  // Not checked here: one update per inserted transition. That is the replay rate limiter's
  // job (samples_per_insert = batch size); the learner only stops at the env-step budget.
  EXPECT_TRUE((*server)->Stop().ok());
}

}  // namespace
}  // namespace spirl::learner
