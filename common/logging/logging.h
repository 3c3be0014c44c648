#pragma once
// Process-wide logging setup on spdlog: every line carries time, level and the component
// (e.g. "learner", "actor-3"), and goes to stderr so stdout stays free for command output.
// Call InitLogging once at start-up, before other threads log.

#include <spdlog/common.h>

#include <string_view>

#include "common/status.h"

namespace spirl::logging {

// The accepted level names, in increasing severity.
inline constexpr std::string_view kLogLevelNames[] = {"trace", "debug", "info", "warn", "error"};

// "trace|debug|info|warn|error" for messages and flag help.
inline constexpr std::string_view kLogLevelChoices = "trace|debug|info|warn|error";

// Parses one of kLogLevelNames (exact, lower case). InvalidArgument naming the choices
// otherwise, e.g. `unknown log level "loud" (expected trace|debug|info|warn|error)`.
StatusOr<spdlog::level::level_enum> ParseLogLevel(std::string_view name);

// Installs a stderr logger named `component` as spdlog's default, with pattern
// "2026-01-02 03:04:05.678 I learner] message" and the given level; warnings and errors are
// flushed at once. May be called again to change level or component.
Status InitLogging(std::string_view level, std::string_view component);

// The line prefix pattern that InitLogging installs for `component` (exposed for tests).
std::string LogPattern(std::string_view component);

}  // namespace spirl::logging
