#include "envs/block_stack/tower_metrics.h"

#include <algorithm>
#include <cmath>

namespace spirl::envs {

double LiftHeight(const BlockCentre& b, const TowerTolerances& t) { return b.z - t.block_size / 2; }

bool RestsOn(const BlockCentre& top, const BlockCentre& bottom, const TowerTolerances& t) {
  const double dz = top.z - bottom.z;
  return std::abs(top.y - bottom.y) < t.rest_overlap * t.block_size &&
         dz > t.rest_dz_min * t.block_size && dz < t.rest_dz_max * t.block_size;
}

double CountedTowerHeight(const TowerState& state, const std::vector<bool>& counted) {
  double height = 0.0;
  for (size_t i = 0; i < state.supported.size() && i < counted.size(); ++i) {
    if (state.supported[i] && counted[i]) height = std::max(height, state.lift_height[i]);
  }
  return height;
}

TowerState ComputeTowerState(std::span<const BlockCentre> blocks, const TowerTolerances& t) {
  const int n = static_cast<int>(blocks.size());
  TowerState s;
  s.lifted.assign(n, false);
  s.above.assign(n, false);
  s.supported.assign(n, false);
  s.lift_height.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    s.lift_height[i] = std::max(0.0, LiftHeight(blocks[i], t));
    s.lifted[i] = LiftHeight(blocks[i], t) > t.lifted * t.block_size;
    s.supported[i] = !s.lifted[i];
    if (!s.lifted[i]) continue;
    for (int j = 0; j < n && !s.above[i]; ++j) {
      s.above[i] = j != i && std::abs(blocks[i].y - blocks[j].y) < t.above_overlap * t.block_size &&
                   blocks[i].z - blocks[j].z > t.above_dz_min * t.block_size;
    }
  }
  // Support spreads upwards from the table: a block resting on a supported one is supported.
  // Each pass settles at least one more level, so n passes reach every tower's top.
  for (int pass = 0; pass < n; ++pass) {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      if (s.supported[i]) continue;
      for (int j = 0; j < n; ++j) {
        if (j != i && s.supported[j] && RestsOn(blocks[i], blocks[j], t)) {
          s.supported[i] = changed = true;
          break;
        }
      }
    }
    if (!changed) break;
  }
  for (int i = 0; i < n; ++i) {
    if (s.supported[i]) s.tower_height = std::max(s.tower_height, s.lift_height[i]);
  }
  s.stacked_blocks = static_cast<int>(std::lround(s.tower_height / t.block_size));
  return s;
}

}  // namespace spirl::envs
