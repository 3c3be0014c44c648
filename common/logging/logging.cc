#include "common/logging/logging.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <string>

namespace spirl::logging {

StatusOr<spdlog::level::level_enum> ParseLogLevel(std::string_view name) {
  if (name == "trace") return spdlog::level::trace;
  if (name == "debug") return spdlog::level::debug;
  if (name == "info") return spdlog::level::info;
  if (name == "warn") return spdlog::level::warn;
  if (name == "error") return spdlog::level::err;
  return InvalidArgumentError("unknown log level \"" + std::string(name) + "\" (expected " +
                              std::string(kLogLevelChoices) + ")");
}

std::string LogPattern(std::string_view component) {
  std::string escaped;  // '%' starts a pattern flag in spdlog
  for (char c : component) {
    if (c == '%') escaped.push_back('%');
    escaped.push_back(c);
  }
  // %L: one-letter level (T D I W E); %^...%$: colour range when stderr is a terminal.
  return "%Y-%m-%d %H:%M:%S.%e %^%L%$ " + escaped + "] %v";
}

Status InitLogging(std::string_view level, std::string_view component) {
  SPIRL_ASSIGN_OR_RETURN(spdlog::level::level_enum parsed, ParseLogLevel(level));
  if (component.empty()) return InvalidArgumentError("InitLogging: empty component name");
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>(std::string(component), std::move(sink));
  logger->set_pattern(LogPattern(component));
  logger->set_level(parsed);
  logger->flush_on(spdlog::level::warn);
  spdlog::set_default_logger(std::move(logger));
  return OkStatus();
}

}  // namespace spirl::logging
