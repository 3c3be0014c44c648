#include "common/dataset/episode.h"

#include <cmath>
#include <string>

namespace spirl::dataset {
namespace {

// Returns the index of the first non-finite value, or -1.
int64_t FirstNonFinite(const std::vector<float>& values) {
  // Branch-free scan first (vectorises); locate the culprit only when there is one.
  bool all_finite = true;
  for (float v : values) all_finite &= std::isfinite(v);
  if (all_finite) return -1;
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) return static_cast<int64_t>(i);
  }
  return -1;
}

Status CheckFinite(const std::vector<float>& values, const char* field, int dim) {
  const int64_t i = FirstNonFinite(values);
  if (i < 0) return OkStatus();
  const float v = values[static_cast<size_t>(i)];
  return InvalidArgumentError(std::string(field) + "[" + std::to_string(i) + "] (step " +
                              std::to_string(i / dim) + ", dim " + std::to_string(i % dim) +
                              ") is " + (std::isnan(v) ? "NaN" : (v > 0 ? "+Inf" : "-Inf")));
}

Status CheckSize(const std::vector<float>& values, const char* field, int length, int dim,
                 const char* dim_name) {
  const size_t expected = static_cast<size_t>(length) * static_cast<size_t>(dim);
  if (values.size() == expected) return OkStatus();
  return InvalidArgumentError(std::string(field) + " has " + std::to_string(values.size()) +
                              " values, expected length " + std::to_string(length) + " x " +
                              dim_name + " " + std::to_string(dim) + " = " +
                              std::to_string(expected));
}

}  // namespace

void Episode::Clear() {
  layout_id = 0;
  seed = 0;
  success = false;
  observations.clear();
  actions.clear();
  rewards.clear();
}

Status ValidateEpisode(const Episode& episode, int obs_dim, int action_dim) {
  if (obs_dim <= 0 || action_dim <= 0) {
    return InvalidArgumentError("obs_dim and action_dim must be positive, got " +
                                std::to_string(obs_dim) + " and " + std::to_string(action_dim));
  }
  const int length = episode.length();
  if (length == 0) return InvalidArgumentError("episode has no steps (rewards is empty)");
  SPIRL_RETURN_IF_ERROR(
      CheckSize(episode.observations, "observations", length, obs_dim, "obs_dim"));
  SPIRL_RETURN_IF_ERROR(CheckSize(episode.actions, "actions", length, action_dim, "action_dim"));
  SPIRL_RETURN_IF_ERROR(CheckFinite(episode.observations, "observations", obs_dim));
  SPIRL_RETURN_IF_ERROR(CheckFinite(episode.actions, "actions", action_dim));
  SPIRL_RETURN_IF_ERROR(CheckFinite(episode.rewards, "rewards", 1));
  return OkStatus();
}

}  // namespace spirl::dataset
