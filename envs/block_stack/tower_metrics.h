#pragma once
// Tower geometry of the planar block scene, as pure functions of the blocks' centres (y, z):
// which block rests on which, which blocks are supported (on the table, or on a supported
// block), and the height of the highest supported tower. Used by the reward, the
// "stacked blocks" metric and the scripted policy's checks.

#include <span>
#include <vector>

namespace spirl::envs {

// A block centre in the y-z plane (metres; the table is z = 0).
struct BlockCentre {
  double y = 0.0;
  double z = 0.0;
};

// Tolerances of the tower tests, as fractions of the block size.
struct TowerTolerances {
  double block_size = 0.05;
  double lifted = 0.5;        // a block is lifted when its bottom is this high off the table
  double rest_gap = 0.3;      // resting: |z_top - z_bottom - size| below this
  double rest_overlap = 0.6;  // resting/above: |y_top - y_bottom| below this
};

// Facts about one scene.
struct TowerState {
  std::vector<bool> lifted;     // bottom above the lifted threshold
  std::vector<bool> above;      // lifted and over another block (|dy| small, higher)
  std::vector<bool> supported;  // on the table, or resting on a supported block
  double tower_height = 0.0;    // max over supported blocks of (z - size / 2), metres
  int stacked_blocks = 0;       // blocks in the highest tower above its first one
};

// Height of a block's bottom above the table.
double LiftHeight(const BlockCentre& b, const TowerTolerances& t);
// Whether `top` rests on `bottom` (touching, overlapping in y).
bool RestsOn(const BlockCentre& top, const BlockCentre& bottom, const TowerTolerances& t);

// Computes every fact for `blocks`.
TowerState ComputeTowerState(std::span<const BlockCentre> blocks, const TowerTolerances& t);

}  // namespace spirl::envs
