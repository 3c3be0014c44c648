// ParameterClient against a fake learner (PUB + snapshot ROUTER over tcp loopback), and
// loading snapshots into a real PolicyNet.

#include "actor/service/parameter_client.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <thread>

#include "actor/service/policy_snapshot.h"
#include "common/config/config_errors.h"
#include "common/config/train_config.h"
#include "common/model/skill_model.h"
#include "common/model/skill_model_config.h"
#include "common/nn/parameter_io.h"
#include "tests/actor/service/fakes.h"

namespace spirl::actor {
namespace {

using std::chrono::milliseconds;
constexpr milliseconds kDeadline{5000};
using fakes::FakeLearner;

ObsSpec MazeSpec() {
  ObsSpec spec;
  spec.Add("position", 2);
  spec.Add("velocity", 2);
  spec.Add("walls", 16);
  spec.Add("goal", 2);
  return spec;
}

// A SPiRL policy of the maze's shape, initialised from `seed`.
std::unique_ptr<model::PolicyNet> MakePolicy(uint64_t seed) {
  proto::SkillModelConfig skill;
  config::ConfigErrors errors;
  model::ResolveSkillModelConfig(&skill, "maze", errors);
  skill.set_prior_layers(3);
  skill.set_hidden(32);
  proto::SacAgentConfig agent;
  config::ResolveSacAgentConfig(&agent, errors);
  nn::Rng rng(seed);
  return model::PolicyNet::Create(agent, MazeSpec(), 10, &skill, &rng).value();
}

proto::ParameterSnapshot SnapshotOf(model::PolicyNet* policy, uint64_t version) {
  proto::ParameterSnapshot s;
  s.set_version(version);
  s.set_updates(version * 50);
  *s.mutable_policy() = PolicyTensors(policy).value();
  return s;
}

// Polls until a snapshot arrives or the deadline passes.
std::optional<proto::ParameterSnapshot> PollUntilAny(ParameterClient& client,
                                                     milliseconds timeout = kDeadline) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto s = client.Poll(milliseconds(20))) return s;
  }
  return std::nullopt;
}

TEST(ParameterClientTest, GetsTheCurrentSnapshotOnConnectWithoutWaitingForAPublish) {
  auto policy = MakePolicy(1);
  FakeLearner learner;
  learner.SetReplies({SnapshotOf(policy.get(), 1)});
  auto client =
      ParameterClient::Create({.params = learner.params(), .snapshot = learner.snapshot()}).value();
  std::optional<proto::ParameterSnapshot> s = PollUntilAny(*client);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->version(), 1u);
  EXPECT_GT(s->policy().tensors_size(), 0);
  EXPECT_EQ(client->version(), 1u);
  EXPECT_GE(learner.requests(), 1);
  EXPECT_EQ(learner.last_have_version() == 0 || learner.last_have_version() == 1, true);
}

TEST(ParameterClientTest, PublishedNewerVersionsReplaceOlderOnes) {
  auto policy = MakePolicy(1);
  FakeLearner learner;
  learner.SetReplies({SnapshotOf(policy.get(), 1)});
  auto client =
      ParameterClient::Create({.params = learner.params(), .snapshot = learner.snapshot()}).value();
  ASSERT_EQ(PollUntilAny(*client)->version(), 1u);
  // PUB/SUB drops messages until the subscription has reached the publisher: publish until
  // the client sees the new version.
  std::optional<proto::ParameterSnapshot> s;
  const auto deadline = std::chrono::steady_clock::now() + kDeadline;
  while (!s && std::chrono::steady_clock::now() < deadline) {
    learner.Publish(SnapshotOf(policy.get(), 7));
    s = client->Poll(milliseconds(20));
  }
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->version(), 7u);
  EXPECT_EQ(client->version(), 7u);
}

TEST(ParameterClientTest, AnOlderSnapshotArrivingAfterANewerOneIsIgnored) {
  auto policy = MakePolicy(1);
  FakeLearner learner;
  // The reply to the request holds version 4 and then (stale) version 2 with tensors.
  proto::ParameterSnapshot stale = SnapshotOf(policy.get(), 2);
  learner.SetReplies({SnapshotOf(policy.get(), 4), stale});
  auto client =
      ParameterClient::Create({.params = learner.params(), .snapshot = learner.snapshot()}).value();
  std::optional<proto::ParameterSnapshot> s = PollUntilAny(*client);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->version(), 4u);
  for (int i = 0; i < 10; ++i) {
    std::optional<proto::ParameterSnapshot> later = client->Poll(milliseconds(10));
    EXPECT_FALSE(later.has_value()) << "got version " << later->version();
  }
  EXPECT_EQ(client->version(), 4u);
}

TEST(ParameterClientTest, AsksAgainWhenTheLearnerRestartsAndGetsItsSnapshotWithoutAPublish) {
  auto policy = MakePolicy(1);
  auto first = std::make_unique<FakeLearner>();
  first->SetReplies({SnapshotOf(policy.get(), 3)});
  const std::string params = first->params(), snapshot = first->snapshot();
  auto client = ParameterClient::Create({.params = params, .snapshot = snapshot}).value();
  ASSERT_EQ(PollUntilAny(*client)->version(), 3u);
  first.reset();  // the learner goes away and comes back on the same ports with version 5
  std::unique_ptr<FakeLearner> second;
  const auto deadline = std::chrono::steady_clock::now() + kDeadline;
  while (!second && std::chrono::steady_clock::now() < deadline) {
    second = std::make_unique<FakeLearner>(params, snapshot);
    if (!second->ok()) {  // the old sockets may still hold the ports for a moment
      second.reset();
      client->Poll(milliseconds(10));
    }
  }
  ASSERT_TRUE(second);
  second->SetReplies({SnapshotOf(policy.get(), 5)});
  std::optional<proto::ParameterSnapshot> s = PollUntilAny(*client, milliseconds(10000));
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->version(), 5u);
  EXPECT_EQ(second->last_have_version(), 3u);
}

TEST(PolicySnapshotTest, LoadingASnapshotMakesThePolicyActLikeTheLearners) {
  auto learner_policy = MakePolicy(1);
  auto actor_policy = MakePolicy(2);
  nn::Rng rng(3);
  const nn::Matrix obs = rng.NormalMatrix(MazeSpec().dim, 5);
  nn::Rng a(4), b(4);
  ASSERT_FALSE(learner_policy->Act(obs, &a, true).isApprox(actor_policy->Act(obs, &b, true)));
  ASSERT_TRUE(LoadPolicySnapshot(SnapshotOf(learner_policy.get(), 3), actor_policy.get()).ok());
  EXPECT_TRUE(learner_policy->Act(obs, &a, true).isApprox(actor_policy->Act(obs, &b, true), 1e-6f));
}

TEST(PolicySnapshotTest, ASnapshotWithAWrongTensorShapeIsRejectedAndTheOldParametersKept) {
  auto learner_policy = MakePolicy(1);
  auto actor_policy = MakePolicy(2);
  proto::ParameterSnapshot bad = SnapshotOf(learner_policy.get(), 9);
  ASSERT_GT(bad.policy().tensors_size(), 2);
  // Every tensor but the last is right, so a partial load would be visible.
  proto::Tensor* last = bad.mutable_policy()->mutable_tensors(bad.policy().tensors_size() - 1);
  const std::string name = last->name();
  last->clear_shape();
  last->add_shape(last->data_size() + 1);
  last->add_data(0.0f);
  std::vector<nn::Matrix> before;
  for (nn::Parameter* p : actor_policy->State()) before.push_back(p->value);
  Status s = LoadPolicySnapshot(bad, actor_policy.get());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find(name), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("version 9"), std::string::npos) << s.ToString();
  const nn::ParameterList after = actor_policy->State();
  ASSERT_EQ(after.size(), before.size());
  for (size_t i = 0; i < before.size(); ++i)
    EXPECT_EQ(after[i]->value, before[i]) << after[i]->name;
}

TEST(PolicySnapshotTest, ASnapshotWithoutTensorsIsRejected) {
  auto actor_policy = MakePolicy(2);
  proto::ParameterSnapshot empty;
  empty.set_version(5);
  EXPECT_FALSE(LoadPolicySnapshot(empty, actor_policy.get()).ok());
}

}  // namespace
}  // namespace spirl::actor
