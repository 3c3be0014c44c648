#include "common/dataset/dataset_stats_format.h"

#include <cmath>
#include <cstdio>

namespace spirl::dataset {
namespace {

std::string Number(double v) {
  if (!std::isfinite(v)) return "null";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.9g", v);
  return buffer;
}

std::string Fixed(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%12.5g", v);
  return buffer;
}

std::string SummaryJson(const SummaryStats& s) {
  return "{\"mean\":" + Number(s.mean) + ",\"std\":" + Number(s.std) + ",\"min\":" + Number(s.min) +
         ",\"max\":" + Number(s.max) + "}";
}

std::string SummaryListJson(const std::vector<SummaryStats>& list) {
  std::string out = "[";
  for (size_t i = 0; i < list.size(); ++i) {
    if (i > 0) out += ",";
    out += SummaryJson(list[i]);
  }
  return out + "]";
}

std::string SummaryText(const SummaryStats& s) {
  return "mean " + Number(s.mean) + "  std " + Number(s.std) + "  min " + Number(s.min) + "  max " +
         Number(s.max);
}

void AppendTableRow(std::string* out, const std::string& label, const std::string& part,
                    const SummaryStats& s) {
  char buffer[160];
  std::snprintf(buffer, sizeof(buffer), "  %-10s %-14s", label.c_str(), part.c_str());
  *out += buffer;
  *out += Fixed(s.mean) + Fixed(s.std) + Fixed(s.min) + Fixed(s.max) + "\n";
}

}  // namespace

std::string JsonQuote(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof(buffer), "\\u%04x", static_cast<unsigned char>(c));
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string FormatDatasetStatsText(const DatasetStats& stats, std::string_view path) {
  const DatasetHeader& h = stats.header;
  std::string out;
  out += "dataset:          " + std::string(path) + "\n";
  out += "format version:   " + std::to_string(h.format_version) + "\n";
  out += "domain:           " + h.domain + "\n";
  out += "obs_dim:          " + std::to_string(h.obs_dim) + "\n";
  out += "action_dim:       " + std::to_string(h.action_dim) + "\n";
  if (!h.obs_parts.empty()) {
    out += "obs parts:        ";
    for (size_t i = 0; i < h.obs_parts.size(); ++i) {
      const ObsPart& p = h.obs_parts[i];
      if (i > 0) out += ", ";
      out +=
          p.name + " [" + std::to_string(p.offset) + ", " + std::to_string(p.offset + p.size) + ")";
    }
    out += "\n";
  }
  out += "generator:        " + h.generator + "\n";
  out += "episodes:         " + std::to_string(stats.episodes) + "\n";
  out += "steps:            " + std::to_string(stats.steps) + "\n";
  out += "episode length:   min " + std::to_string(stats.min_length) + "  mean " +
         Number(stats.mean_length) + "  max " + std::to_string(stats.max_length) + "\n";
  out += "success fraction: " + Number(stats.success_fraction) + "\n";
  out += "reward per step:  " + SummaryText(stats.reward) + "\n";
  out += "episode return:   " + SummaryText(stats.episode_return) + "\n";
  char heading[160];
  std::snprintf(heading, sizeof(heading), "  %-10s %-14s%12s%12s%12s%12s\n", "dimension", "part",
                "mean", "std", "min", "max");
  out += "observations:\n";
  out += heading;
  for (size_t d = 0; d < stats.observation.size(); ++d) {
    AppendTableRow(&out, "obs[" + std::to_string(d) + "]", h.PartNameOf(static_cast<int>(d)),
                   stats.observation[d]);
  }
  out += "actions:\n";
  out += heading;
  for (size_t d = 0; d < stats.action.size(); ++d) {
    AppendTableRow(&out, "act[" + std::to_string(d) + "]", "", stats.action[d]);
  }
  return out;
}

std::string FormatDatasetStatsJson(const DatasetStats& stats, std::string_view path) {
  const DatasetHeader& h = stats.header;
  std::string out = "{\"path\":" + JsonQuote(path);
  out += ",\"header\":{\"format_version\":" + std::to_string(h.format_version);
  out += ",\"domain\":" + JsonQuote(h.domain);
  out += ",\"obs_dim\":" + std::to_string(h.obs_dim);
  out += ",\"action_dim\":" + std::to_string(h.action_dim);
  out += ",\"obs_parts\":[";
  for (size_t i = 0; i < h.obs_parts.size(); ++i) {
    const ObsPart& p = h.obs_parts[i];
    if (i > 0) out += ",";
    out += "{\"name\":" + JsonQuote(p.name) + ",\"offset\":" + std::to_string(p.offset) +
           ",\"size\":" + std::to_string(p.size) + "}";
  }
  out += "],\"generator\":" + JsonQuote(h.generator) + "}";
  out += ",\"episodes\":" + std::to_string(stats.episodes);
  out += ",\"steps\":" + std::to_string(stats.steps);
  out += ",\"length\":{\"min\":" + std::to_string(stats.min_length) +
         ",\"mean\":" + Number(stats.mean_length) + ",\"max\":" + std::to_string(stats.max_length) +
         "}";
  out += ",\"success_fraction\":" + Number(stats.success_fraction);
  out += ",\"reward\":" + SummaryJson(stats.reward);
  out += ",\"episode_return\":" + SummaryJson(stats.episode_return);
  out += ",\"observation\":" + SummaryListJson(stats.observation);
  out += ",\"action\":" + SummaryListJson(stats.action);
  return out + "}";
}

}  // namespace spirl::dataset
