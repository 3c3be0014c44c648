// Text-format config loading, the ConfigErrors collector, and RunConfig validation.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "common/config/config_errors.h"
#include "common/config/run_config.h"
#include "common/config/text_config.h"
#include "common/io/atomic_file.h"
#include "common/io/temp_dir.h"
#include "proto/config.pb.h"

namespace spirl::config {
namespace {

using ::testing::HasSubstr;

TEST(TextConfigTest, ParsesFieldsAndComments) {
  StatusOr<proto::RunConfig> config = ParseTextConfig<proto::RunConfig>(
      "# a run\nrun_dir: \"runs/maze\"\nseed: 42  # master seed\nlog_level: \"debug\"\n",
      "run.pbtxt");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  EXPECT_EQ(config->run_dir(), "runs/maze");
  EXPECT_EQ(config->seed(), 42u);
  EXPECT_EQ(config->log_level(), "debug");
}

TEST(TextConfigTest, UnknownFieldIsAnErrorWithFileLineAndColumn) {
  StatusOr<proto::RunConfig> config =
      ParseTextConfig<proto::RunConfig>("seed: 1\n  sed: 2\n", "run.pbtxt");
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(config.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(config.status().message(), HasSubstr("run.pbtxt:2:"));
  EXPECT_THAT(config.status().message(), HasSubstr("no field named \"sed\""));
}

TEST(TextConfigTest, SyntaxAndTypeErrorsNameThePosition) {
  StatusOr<proto::RunConfig> bad_type =
      ParseTextConfig<proto::RunConfig>("seed: \"abc\"\n", "a.pbtxt");
  ASSERT_FALSE(bad_type.ok());
  EXPECT_THAT(bad_type.status().message(), HasSubstr("a.pbtxt:1:7: "));
  StatusOr<proto::RunConfig> negative = ParseTextConfig<proto::RunConfig>("seed: -1\n", "b.pbtxt");
  ASSERT_FALSE(negative.ok());
  EXPECT_THAT(negative.status().message(), HasSubstr("b.pbtxt:1:"));
  StatusOr<proto::RunConfig> unterminated =
      ParseTextConfig<proto::RunConfig>("run_dir: \"x\nseed: 3\n", "c.pbtxt");
  ASSERT_FALSE(unterminated.ok());
  EXPECT_THAT(unterminated.status().message(), HasSubstr("c.pbtxt:1:"));
}

TEST(TextConfigTest, RepeatedScalarFieldIsAnError) {
  StatusOr<proto::RunConfig> config =
      ParseTextConfig<proto::RunConfig>("seed: 1\nseed: 2\n", "run.pbtxt");
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("run.pbtxt:2:"));
}

TEST(TextConfigTest, FieldNumbersAreNotAccepted) {
  EXPECT_FALSE(ParseTextConfig<proto::RunConfig>("2: 5\n", "run.pbtxt").ok());
}

TEST(TextConfigTest, EmptyTextGivesDefaults) {
  StatusOr<proto::RunConfig> config = ParseTextConfig<proto::RunConfig>("", "empty.pbtxt");
  ASSERT_TRUE(config.ok());
  EXPECT_EQ(config->seed(), 0u);
}

TEST(TextConfigTest, PrintedConfigParsesBackToTheSameMessage) {
  proto::RunConfig config;
  config.set_run_dir("runs/\"quoted\" dir/é");
  config.set_seed(18446744073709551615ull);
  config.set_log_level("warn");
  const std::string text = PrintTextConfig(config);
  EXPECT_THAT(text, HasSubstr("log_level: \"warn\""));
  StatusOr<proto::RunConfig> back = ParseTextConfig<proto::RunConfig>(text, "printed");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->SerializeAsString(), config.SerializeAsString());
}

// A refused config names every field that differs, on one line, and nothing when equal.
TEST(TextConfigTest, DescribedDifferencesNameEachChangedFieldOnOneLine) {
  proto::RunConfig stored;
  stored.set_run_dir("runs/a");
  stored.set_seed(1);
  EXPECT_EQ(DescribeConfigDifferences(stored, stored), "");
  proto::RunConfig given = stored;
  given.set_seed(2);
  given.set_log_level("warn");
  const std::string described = DescribeConfigDifferences(stored, given);
  EXPECT_THAT(described, HasSubstr("seed: 1 -> 2"));
  EXPECT_THAT(described, HasSubstr("log_level"));
  EXPECT_THAT(described, HasSubstr("; "));
  EXPECT_EQ(described.find('\n'), std::string::npos) << described;
  EXPECT_EQ(described.find('\0'), std::string::npos) << described;
}

TEST(TextConfigTest, LoadsSavedFileAndReportsMissingFile) {
  auto dir = io::TempDirectory::Create("config_test_", ::testing::TempDir());
  ASSERT_TRUE(dir.ok());
  proto::RunConfig config;
  config.set_seed(9);
  const std::string path = dir->File("run.pbtxt");
  ASSERT_TRUE(SaveTextConfig(path, config).ok());
  StatusOr<proto::RunConfig> loaded = LoadTextConfig<proto::RunConfig>(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(loaded->seed(), 9u);

  StatusOr<proto::RunConfig> missing = LoadTextConfig<proto::RunConfig>(dir->File("no.pbtxt"));
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr("no.pbtxt"));
}

TEST(TextConfigTest, ErrorsInAFileNameThatFile) {
  auto dir = io::TempDirectory::Create("config_test_", ::testing::TempDir());
  ASSERT_TRUE(dir.ok());
  const std::string path = dir->File("bad.pbtxt");
  ASSERT_TRUE(io::WriteFileAtomically(path, "seed: 1\nlog_lvl: \"info\"\n").ok());
  StatusOr<proto::RunConfig> loaded = LoadTextConfig<proto::RunConfig>(path);
  ASSERT_FALSE(loaded.ok());
  EXPECT_THAT(loaded.status().message(), HasSubstr(path + ":2:"));
}

TEST(TextConfigTest, LoadAndValidateFillsDefaultsAndPrefixesValidationErrorsWithThePath) {
  auto dir = io::TempDirectory::Create("config_test_", ::testing::TempDir());
  ASSERT_TRUE(dir.ok());
  const std::string good = dir->File("good.pbtxt");
  ASSERT_TRUE(io::WriteFileAtomically(good, "seed: 3\n").ok());
  auto validate = [](proto::RunConfig* c) { return ValidateRunConfig(c); };
  StatusOr<proto::RunConfig> config = LoadAndValidateTextConfig<proto::RunConfig>(good, validate);
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  EXPECT_EQ(config->run_dir(), "runs/default");

  const std::string bad = dir->File("bad.pbtxt");
  ASSERT_TRUE(io::WriteFileAtomically(bad, "log_level: \"loud\"\n").ok());
  config = LoadAndValidateTextConfig<proto::RunConfig>(bad, validate);
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(config.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(config.status().message(), HasSubstr(bad + ": invalid config: log_level: "));
}

TEST(ConfigErrorsTest, IsOkWhenNothingWasRecorded) {
  ConfigErrors errors;
  EXPECT_TRUE(errors.RequirePositive("batch_size", 256));
  EXPECT_TRUE(errors.RequireInRange("tau", 0.005, 0.0, 1.0));
  EXPECT_TRUE(errors.RequireOneOf("kind", "maze", {"maze", "kitchen"}));
  EXPECT_TRUE(errors.RequireNonEmpty("name", "x"));
  EXPECT_TRUE(errors.ok());
  EXPECT_TRUE(errors.ToStatus().ok());
}

TEST(ConfigErrorsTest, GathersEveryErrorWithNestedFieldPathsIntoOneStatus) {
  ConfigErrors errors;
  EXPECT_FALSE(errors.RequirePositive("batch_size", 0));
  ConfigErrors sac = errors.Nested("sac");
  EXPECT_FALSE(sac.RequireInRange("tau", 1.5, 0.0, 1.0));
  EXPECT_FALSE(sac.Nested("critic").RequirePositive("hidden", -3));
  EXPECT_FALSE(errors.RequireOneOf("env", "kitchn", {"maze", "kitchen"}));
  EXPECT_FALSE(errors.RequireNonEmpty("run_dir", ""));
  sac.Add("alpha", "must be set when auto_alpha is false");
  EXPECT_FALSE(errors.ok());
  ASSERT_EQ(errors.errors().size(), 6u);
  EXPECT_EQ(errors.errors()[0], "batch_size: must be > 0, got 0");
  EXPECT_EQ(errors.errors()[1], "sac.tau: must be in [0, 1], got 1.5");
  EXPECT_EQ(errors.errors()[2], "sac.critic.hidden: must be > 0, got -3");
  EXPECT_EQ(errors.errors()[3], "env: must be one of maze|kitchen, got \"kitchn\"");
  EXPECT_EQ(errors.errors()[4], "run_dir: must not be empty");
  EXPECT_EQ(errors.errors()[5], "sac.alpha: must be set when auto_alpha is false");
  Status status = errors.ToStatus();
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("invalid config: batch_size: must be > 0, got 0; "
                                          "sac.tau: must be in [0, 1], got 1.5; "));
}

TEST(ConfigErrorsTest, NanIsNeverInRange) {
  ConfigErrors errors;
  EXPECT_FALSE(errors.RequireInRange("lr", std::nan(""), 0.0, 1.0));
  EXPECT_FALSE(errors.RequirePositive("lr", std::nan("")));
  EXPECT_EQ(errors.errors().size(), 2u);
}

TEST(RunConfigTest, FillsDefaultRunDirAndLogLevel) {
  proto::RunConfig config;
  ASSERT_TRUE(ValidateRunConfig(&config).ok());
  EXPECT_EQ(config.run_dir(), "runs/default");
  EXPECT_EQ(config.log_level(), "info");
}

TEST(RunConfigTest, KeepsGivenValuesAndAcceptsEveryLevel) {
  for (const char* level : {"trace", "debug", "info", "warn", "error"}) {
    proto::RunConfig config;
    config.set_run_dir("runs/x");
    config.set_log_level(level);
    ASSERT_TRUE(ValidateRunConfig(&config).ok()) << level;
    EXPECT_EQ(config.run_dir(), "runs/x");
    EXPECT_EQ(config.log_level(), level);
  }
}

TEST(RunConfigTest, RejectsUnknownLogLevelNamingFieldAndChoices) {
  proto::RunConfig config;
  config.set_log_level("verbose");
  Status status = ValidateRunConfig(&config);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(),
            "invalid config: log_level: must be one of trace|debug|info|warn|error, got "
            "\"verbose\"");
}

TEST(RunConfigTest, NestedValidationPrefixesTheFieldPath) {
  proto::RunConfig config;
  config.set_log_level("INFO");
  ConfigErrors errors;
  ValidateRunConfig(&config, errors.Nested("run"));
  ASSERT_EQ(errors.errors().size(), 1u);
  EXPECT_THAT(errors.errors()[0], HasSubstr("run.log_level: must be one of"));
}

}  // namespace
}  // namespace spirl::config
