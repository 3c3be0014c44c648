#include "collect/collect_report.h"

#include <cstdarg>
#include <cstdio>

#include "env_spec/kitchen/kitchen_subtasks.h"

namespace spirl::collect {
namespace {

// printf into a std::string.
[[gnu::format(printf, 1, 2)]] std::string Format(const char* format, ...) {
  va_list args;
  va_start(args, format);
  va_list copy;
  va_copy(copy, args);
  const int size = std::vsnprintf(nullptr, 0, format, copy);
  va_end(copy);
  std::string text(size > 0 ? size : 0, '\0');
  if (size > 0) std::vsnprintf(text.data(), text.size() + 1, format, args);
  va_end(args);
  return text;
}

}  // namespace

std::string MazeProgressCounts(const MazeCollectSummary& s, int64_t total_episodes) {
  return Format("%lld/%lld episodes  %lld steps  %lld layouts  success %.3f",
                static_cast<long long>(s.episodes), static_cast<long long>(total_episodes),
                static_cast<long long>(s.steps), static_cast<long long>(s.layouts),
                s.planner_success_rate());
}

std::string BlockStackProgressCounts(const BlockStackCollectSummary& s) {
  return Format("%lld episodes  %lld steps  towers %.3f", static_cast<long long>(s.episodes),
                static_cast<long long>(s.steps), s.success_rate());
}

std::string KitchenProgressCounts(const KitchenCollectSummary& s) {
  return Format("%lld episodes  %lld steps  subtasks %.3f", static_cast<long long>(s.episodes),
                static_cast<long long>(s.steps), s.overall_success_rate());
}

std::string MazeSummaryJson(const std::string& out, const MazeCollectSummary& s,
                            const MazeCollectOptions& options, uint64_t bytes) {
  return Format(
      "{\"out\":\"%s\",\"episodes\":%lld,\"steps\":%lld,\"attempts\":%lld,\"reached_goal\":%lld,"
      "\"planner_success_rate\":%.4f,\"dropped_short\":%lld,\"layouts\":%lld,\"workers\":%d,"
      "\"bytes\":%llu,"
      "\"seconds\":%.2f}",
      out.c_str(), static_cast<long long>(s.episodes), static_cast<long long>(s.steps),
      static_cast<long long>(s.attempts), static_cast<long long>(s.reached_goal),
      s.planner_success_rate(), static_cast<long long>(s.dropped_short),
      static_cast<long long>(s.layouts), options.num_workers,
      static_cast<unsigned long long>(bytes), s.seconds);
}

std::string BlockStackSummaryJson(const std::string& out, const BlockStackCollectSummary& s,
                                  const BlockStackCollectOptions& options, uint64_t bytes) {
  return Format(
      "{\"out\":\"%s\",\"domain\":\"block_stack\",\"episodes\":%lld,\"steps\":%lld,"
      "\"mean_episode_length\":%.1f,\"complete_plans\":%lld,\"towers_attempted\":%lld,"
      "\"towers_built\":%lld,\"towers_failed\":%lld,\"tower_success_rate\":%.4f,"
      "\"placements\":%lld,\"physics_failures\":%lld,\"action_noise\":%g,\"workers\":%d,"
      "\"bytes\":%llu,\"seconds\":%.2f}",
      out.c_str(), static_cast<long long>(s.episodes), static_cast<long long>(s.steps),
      s.episodes ? double(s.steps) / s.episodes : 0.0, static_cast<long long>(s.complete_plans),
      static_cast<long long>(s.towers_attempted), static_cast<long long>(s.towers_built),
      static_cast<long long>(s.towers_failed), s.success_rate(),
      static_cast<long long>(s.placements), static_cast<long long>(s.physics_failures),
      options.policy.action_noise, options.num_workers, static_cast<unsigned long long>(bytes),
      s.seconds);
}

std::string KitchenSummaryJson(const std::string& out, const KitchenCollectSummary& s,
                               const KitchenCollectOptions& options, uint64_t bytes) {
  std::string per_subtask;
  for (envs::kitchen::Subtask t : envs::kitchen::kAllSubtasks) {
    const int i = static_cast<int>(t);
    per_subtask += Format("%s\"%s\":{\"attempted\":%lld,\"succeeded\":%lld,\"rate\":%.4f}",
                          per_subtask.empty() ? "" : ",", envs::kitchen::SubtaskName(t),
                          static_cast<long long>(s.subtasks.attempted[i]),
                          static_cast<long long>(s.subtasks.succeeded[i]), s.success_rate(t));
  }
  return Format(
      "{\"out\":\"%s\",\"domain\":\"kitchen\",\"episodes\":%lld,\"steps\":%lld,"
      "\"mean_episode_length\":%.1f,\"complete_plans\":%lld,\"successful_plans\":%lld,"
      "\"subtask_success_rate\":%.4f,\"subtasks\":{%s},\"physics_failures\":%lld,"
      "\"action_noise\":%g,\"workers\":%d,\"bytes\":%llu,\"seconds\":%.2f}",
      out.c_str(), static_cast<long long>(s.episodes), static_cast<long long>(s.steps),
      s.episodes ? double(s.steps) / s.episodes : 0.0, static_cast<long long>(s.complete_plans),
      static_cast<long long>(s.successful_plans), s.overall_success_rate(), per_subtask.c_str(),
      static_cast<long long>(s.physics_failures), options.policy.action_noise, options.num_workers,
      static_cast<unsigned long long>(bytes), s.seconds);
}

}  // namespace spirl::collect
