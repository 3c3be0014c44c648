#pragma once
// Human-readable and JSON renderings of DatasetStats, as `spirl dataset info` prints them.

#include <string>
#include <string_view>

#include "common/dataset/dataset_stats.h"

namespace spirl::dataset {

// Multi-line text: header fields, episode/step counts, length and success summary, then one
// table row (mean, std, min, max) per observation and action dimension, labelled with the
// observation part it belongs to.
std::string FormatDatasetStatsText(const DatasetStats& stats, std::string_view path);

// One JSON object on one line (no trailing newline):
// {"path":...,"header":{"format_version":1,"domain":...,"obs_dim":...,"action_dim":...,
//  "obs_parts":[{"name":...,"offset":...,"size":...}],"generator":...},"episodes":...,
//  "steps":...,"length":{"min":...,"mean":...,"max":...},"success_fraction":...,
//  "reward":{summary},"episode_return":{summary},"observation":[{summary}...],
//  "action":[{summary}...]} where {summary} is {"mean":..,"std":..,"min":..,"max":..}.
std::string FormatDatasetStatsJson(const DatasetStats& stats, std::string_view path);

// `s` as a quoted JSON string (escapes quotes, backslashes and control characters).
std::string JsonQuote(std::string_view s);

}  // namespace spirl::dataset
