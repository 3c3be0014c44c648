#include "common/logging/logging.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <regex>
#include <sstream>

namespace spirl::logging {
namespace {

using ::testing::HasSubstr;

TEST(LoggingTest, ParsesEveryLevelName) {
  EXPECT_EQ(*ParseLogLevel("trace"), spdlog::level::trace);
  EXPECT_EQ(*ParseLogLevel("debug"), spdlog::level::debug);
  EXPECT_EQ(*ParseLogLevel("info"), spdlog::level::info);
  EXPECT_EQ(*ParseLogLevel("warn"), spdlog::level::warn);
  EXPECT_EQ(*ParseLogLevel("error"), spdlog::level::err);
  for (std::string_view name : kLogLevelNames) EXPECT_TRUE(ParseLogLevel(name).ok()) << name;
}

TEST(LoggingTest, RejectsUnknownLevelNamingTheChoices) {
  for (const char* bad : {"", "INFO", "warning", "loud", "critical"}) {
    StatusOr<spdlog::level::level_enum> level = ParseLogLevel(bad);
    ASSERT_FALSE(level.ok()) << bad;
    EXPECT_EQ(level.status().code(), StatusCode::kInvalidArgument);
    EXPECT_THAT(level.status().message(), HasSubstr("trace|debug|info|warn|error"));
  }
  EXPECT_THAT(ParseLogLevel("loud").status().message(), HasSubstr("\"loud\""));
}

TEST(LoggingTest, InitLoggingSetsDefaultLoggerComponentAndLevel) {
  ASSERT_TRUE(InitLogging("warn", "learner").ok());
  EXPECT_EQ(spdlog::default_logger()->name(), "learner");
  EXPECT_EQ(spdlog::default_logger()->level(), spdlog::level::warn);
  ASSERT_TRUE(InitLogging("debug", "actor-3").ok());  // may be called again
  EXPECT_EQ(spdlog::default_logger()->name(), "actor-3");
  EXPECT_EQ(spdlog::get_level(), spdlog::level::debug);
  EXPECT_FALSE(InitLogging("verbose", "actor").ok());
  EXPECT_FALSE(InitLogging("info", "").ok());
  EXPECT_EQ(spdlog::default_logger()->name(), "actor-3");  // failures change nothing
  ASSERT_TRUE(InitLogging("info", "test").ok());
}

TEST(LoggingTest, PatternShowsTimeLevelAndComponent) {
  std::ostringstream out;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  spdlog::logger logger("replay", sink);
  logger.set_pattern(LogPattern("replay"));
  logger.warn("table {} is full", "uniform");
  const std::regex line(
      R"(\d{4}-\d{2}-\d{2} \d{2}:\d{2}:\d{2}\.\d{3} W replay\] table uniform is full\n)");
  EXPECT_TRUE(std::regex_match(out.str(), line)) << out.str();
}

TEST(LoggingTest, PercentInComponentIsPrintedLiterally) {
  std::ostringstream out;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  spdlog::logger logger("x", sink);
  logger.set_pattern(LogPattern("100%v"));
  logger.info("msg");
  EXPECT_THAT(out.str(), HasSubstr("100%v] msg"));
}

}  // namespace
}  // namespace spirl::logging
