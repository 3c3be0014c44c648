// The service config: documented defaults, errors naming the field, and a fingerprint that
// changes with what the data means but not with paths or socket settings.

#include "common/config/service_config.h"

#include <gtest/gtest.h>

#include "common/config/text_config.h"

namespace spirl::config {
namespace {

proto::ServiceConfig Minimal() {
  auto c =
      ParseTextConfig<proto::ServiceConfig>(R"(train { skill_model: "runs/pretrain" })", "<test>");
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return *c;
}

TEST(ServiceConfigTest, DefaultsGiveOneUpdatePerTransitionAndLoopbackEndpoints) {
  proto::ServiceConfig c = Minimal();
  ASSERT_TRUE(ValidateServiceConfig(&c).ok());
  EXPECT_EQ(c.replay().samples_per_insert(), 256.0);
  EXPECT_EQ(c.replay().min_size_to_sample(), 5000u);
  EXPECT_EQ(c.replay().bind(), kDefaultReplayEndpoint);
  EXPECT_EQ(c.learner().replay(), kDefaultReplayEndpoint);
  EXPECT_EQ(c.actor().params(), kDefaultParamsEndpoint);
  EXPECT_EQ(c.actor().envs(), 16u);
  EXPECT_EQ(c.launch().actors(), 2u);
  EXPECT_EQ(c.replay().session_idle_timeout_s(), 300u);
}

TEST(ServiceConfigTest, ASessionIdleTimeoutOfZeroIsKeptAsNeverExpire) {
  auto c = ParseTextConfig<proto::ServiceConfig>(
      R"(train { skill_model: "runs/pretrain" } replay { session_idle_timeout_s: 0 })", "<test>");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  ASSERT_TRUE(ValidateServiceConfig(&*c).ok());
  EXPECT_EQ(c->replay().session_idle_timeout_s(), 0u);
}

TEST(ServiceConfigTest, BadFieldsAreNamed) {
  proto::ServiceConfig c = Minimal();
  c.mutable_replay()->set_sampler("lifo");
  c.mutable_replay()->set_min_size_to_sample(1000000000);
  c.mutable_actor()->set_envs(100000);
  Status s = ValidateServiceConfig(&c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("replay.sampler"), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("replay.min_size_to_sample"), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("actor.envs"), std::string::npos) << s.ToString();
}

TEST(ServiceConfigTest, TrainSectionErrorsArePrefixed) {
  auto c = ParseTextConfig<proto::ServiceConfig>("train { }", "<test>");
  ASSERT_TRUE(c.ok());
  Status s = ValidateServiceConfig(&*c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("train"), std::string::npos);
  EXPECT_NE(s.message().find("skill_model"), std::string::npos) << s.ToString();
}

TEST(ServiceConfigTest, BootstrappingAtTheTimeLimitIsRefusedInTheService) {
  auto c = ParseTextConfig<proto::ServiceConfig>(
      R"(train { skill_model: "s" bootstrap_at_time_limit: true })", "<test>");
  ASSERT_TRUE(c.ok());
  Status s = ValidateServiceConfig(&*c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("train.bootstrap_at_time_limit"), std::string::npos) << s.ToString();
  auto plain = ParseTextConfig<proto::ServiceConfig>(R"(train { skill_model: "s" })", "<test>");
  ASSERT_TRUE(plain.ok());
  EXPECT_TRUE(ValidateServiceConfig(&*plain).ok());
}

TEST(ServiceConfigTest, NStepTargetsAreAcceptedBoundedAndPartOfTheFingerprint) {
  proto::ServiceConfig one = Minimal();
  one.mutable_train()->set_n_step_targets(1);
  ASSERT_TRUE(ValidateServiceConfig(&one).ok());
  proto::ServiceConfig three = Minimal();
  three.mutable_train()->set_n_step_targets(3);
  ASSERT_TRUE(ValidateServiceConfig(&three).ok());
  // Actors assemble the targets the learner trains on: daemons that disagree must not meet.
  EXPECT_NE(ConfigFingerprint(one), ConfigFingerprint(three));
  proto::ServiceConfig too_many = Minimal();
  too_many.mutable_train()->set_n_step_targets(1000);
  const Status s = ValidateServiceConfig(&too_many);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.ToString().find("n_step_targets"), std::string::npos) << s.ToString();
}

TEST(ServiceConfigTest, FingerprintIgnoresPathsAndSocketsButNotTheTask) {
  proto::ServiceConfig a = Minimal();
  ASSERT_TRUE(ValidateServiceConfig(&a).ok());
  proto::ServiceConfig b = a;
  b.mutable_train()->mutable_run()->set_run_dir("/elsewhere");
  b.mutable_train()->set_skill_model("/other/path");
  b.mutable_replay()->set_bind("tcp://0.0.0.0:9999");
  b.mutable_actor()->set_envs(4);
  EXPECT_EQ(ConfigFingerprint(a), ConfigFingerprint(b));
  EXPECT_EQ(ConfigFingerprint(a).size(), 16u);

  proto::ServiceConfig other_maze = a;
  other_maze.mutable_train()->mutable_env()->set_layout("umaze");
  EXPECT_NE(ConfigFingerprint(a), ConfigFingerprint(other_maze));
  proto::ServiceConfig other_method = a;
  other_method.mutable_train()->mutable_agent()->set_method(proto::SSP_NO_PRIOR);
  EXPECT_NE(ConfigFingerprint(a), ConfigFingerprint(other_method));
}

}  // namespace
}  // namespace spirl::config
