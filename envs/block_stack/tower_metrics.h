#pragma once
// Tower geometry of the planar block scene, as pure functions of the blocks' centres (y, z):
// which block rests on which, which blocks are supported (on the table, or on a supported
// block), and the height of the highest supported tower, in all or only in some blocks (the
// reward and the "stacked blocks" metric count only blocks that were grasped, as the
// reference's HighStackBlockStackEnv does). The tests follow the reference's (clvrai/spirl
// utils/block.py: stacked_on_loose for support, above), in block sizes.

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
  double lifted = 0.5;  // a block is lifted when its bottom is this high off the table
  // Resting on another block (supported by it): centres less than a block apart sideways and
  // dz in (rest_dz_min, rest_dz_max): the reference's (size, 2 size + 5 mm) for its 8 cm
  // blocks (size = half an edge), scaled.
  double rest_overlap = 1.0;
  double rest_dz_min = 0.5;
  double rest_dz_max = 1.0625;
  // Above another block (the lift term's "delivered"): less than half a block apart
  // sideways, and higher by more than above_dz_min (the reference's 2 size - 5 mm).
  double above_overlap = 0.5;
  double above_dz_min = 0.9375;
};

// Facts about one scene.
struct TowerState {
  std::vector<bool> lifted;         // bottom above the lifted threshold
  std::vector<bool> above;          // lifted and over another block (|dy| small, higher)
  std::vector<bool> supported;      // on the table, or resting on a supported block
  std::vector<double> lift_height;  // max(0, bottom above the table), metres
  double tower_height = 0.0;        // max over supported blocks of lift_height, metres
  int stacked_blocks = 0;           // tower_height in block sizes, rounded: any blocks, pushed too
};

// The highest supported block's lift height (metres) among those with counted[i] (the
// reference counts only blocks that were grasped); 0 when there is none.
double CountedTowerHeight(const TowerState& state, const std::vector<bool>& counted);

// Height of a block's bottom above the table.
double LiftHeight(const BlockCentre& b, const TowerTolerances& t);
// Whether `top` rests on `bottom` (touching, overlapping in y).
bool RestsOn(const BlockCentre& top, const BlockCentre& bottom, const TowerTolerances& t);

// Computes every fact for `blocks`.
TowerState ComputeTowerState(std::span<const BlockCentre> blocks, const TowerTolerances& t);

}  // namespace spirl::envs
