#include "envs/block_stack/tower_histogram.h"

#include <sstream>
#include <vector>

#include "common/dataset/dataset_reader.h"
#include "envs/block_stack/tower_metrics.h"

namespace spirl::envs {
namespace {

int StackedIn(std::span<const float> obs, int offset, int num_blocks) {
  std::vector<BlockCentre> blocks(static_cast<size_t>(num_blocks));
  for (int b = 0; b < num_blocks; ++b)
    blocks[b] = {obs[offset + 3 * b + 1], obs[offset + 3 * b + 2]};
  return ComputeTowerState(blocks, TowerTolerances{}).stacked_blocks;
}

std::string Format(const std::map<int, int64_t>& counts, bool json) {
  std::ostringstream out;
  out << "{";
  bool first = true;
  for (const auto& [height, n] : counts) {
    out << (first ? "" : json ? "," : ", ");
    if (json) {
      out << "\"" << height << "\":" << n;
    } else {
      out << height << ": " << n;
    }
    first = false;
  }
  out << "}";
  return out.str();
}

}  // namespace

StatusOr<TowerHistogram> ScanTowerHeights(const std::string& path) {
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<dataset::DatasetReader> reader,
                         dataset::DatasetReader::Open(path));
  const dataset::DatasetHeader& header = reader->header();
  if (header.domain != "block_stack")
    return InvalidArgumentError(path + " is a \"" + header.domain + "\" dataset, not block_stack");
  int offset = -1, num_blocks = 0;
  for (const ObsPart& part : header.obs_parts) {
    if (part.name == "blocks") {
      offset = part.offset;
      num_blocks = part.size / 3;
    }
  }
  if (offset < 0 || num_blocks < 1)
    return InvalidArgumentError(path + " has no \"blocks\" observation part");
  TowerHistogram h;
  dataset::Episode episode;
  while (true) {
    SPIRL_ASSIGN_OR_RETURN(bool more, reader->Next(&episode));
    if (!more) break;
    if (episode.length() == 0) continue;
    ++h.start[StackedIn(episode.observation(0, header.obs_dim), offset, num_blocks)];
    ++h.end[StackedIn(episode.observation(episode.length() - 1, header.obs_dim), offset,
                      num_blocks)];
  }
  return h;
}

std::string FormatTowerHistogramText(const TowerHistogram& h) {
  return "start " + Format(h.start, false) + "  end " + Format(h.end, false);
}

std::string FormatTowerHistogramJson(const TowerHistogram& h) {
  return "{\"start\":" + Format(h.start, true) + ",\"end\":" + Format(h.end, true) + "}";
}

}  // namespace spirl::envs
