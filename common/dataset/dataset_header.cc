#include "common/dataset/dataset_header.h"

#include <algorithm>
#include <set>

namespace spirl::dataset {

std::string DatasetHeader::PartNameOf(int dim) const {
  for (const ObsPart& part : obs_parts) {
    if (dim >= part.offset && dim < part.offset + part.size) return part.name;
  }
  return "";
}

Status ValidateDatasetHeader(const DatasetHeader& header) {
  if (header.domain.empty()) return InvalidArgumentError("dataset header: domain is empty");
  if (header.obs_dim <= 0) {
    return InvalidArgumentError("dataset header: obs_dim must be >= 1, got " +
                                std::to_string(header.obs_dim));
  }
  if (header.action_dim <= 0) {
    return InvalidArgumentError("dataset header: action_dim must be >= 1, got " +
                                std::to_string(header.action_dim));
  }
  std::set<std::string> names;
  std::vector<std::pair<int, int>> ranges;
  for (size_t i = 0; i < header.obs_parts.size(); ++i) {
    const ObsPart& part = header.obs_parts[i];
    const std::string field = "dataset header: obs_parts[" + std::to_string(i) + "]";
    if (part.name.empty()) return InvalidArgumentError(field + ": name is empty");
    if (!names.insert(part.name).second) {
      return InvalidArgumentError(field + ": duplicate name \"" + part.name + "\"");
    }
    if (part.size < 1 || part.offset < 0 ||
        static_cast<int64_t>(part.offset) + part.size > header.obs_dim) {
      return InvalidArgumentError(
          field + " \"" + part.name + "\": [" + std::to_string(part.offset) + ", " +
          std::to_string(static_cast<int64_t>(part.offset) + part.size) +
          ") is empty or outside the observation [0, " + std::to_string(header.obs_dim) + ")");
    }
    ranges.emplace_back(part.offset, part.offset + part.size);
  }
  std::sort(ranges.begin(), ranges.end());
  for (size_t i = 1; i < ranges.size(); ++i) {
    if (ranges[i].first < ranges[i - 1].second) {
      return InvalidArgumentError("dataset header: obs_parts overlap at dimension " +
                                  std::to_string(ranges[i].first));
    }
  }
  return OkStatus();
}

}  // namespace spirl::dataset
