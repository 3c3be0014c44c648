#pragma once
// PriorOutputCache: a frozen prior's network output per state, computed once and looked up by
// the state's exact prior input (the learner's prior never changes during RL, and a replay
// batch repeats the states of earlier batches). Outputs are always computed in zero-padded
// chunks of kChunkColumns columns, so a state's output has the same bits whether it was a
// hit or a miss and whatever batch it came in: results do not depend on the cache's size
// or history. Two-way set-associative: a new state takes the empty or the older slot of its
// set. The prior
// must not change while the cache is used (call Clear() if it does). Not thread-safe.

#include <cstdint>
#include <memory>
#include <vector>

#include "common/model/skill_prior_net.h"
#include "common/nn/tensor.h"

namespace spirl::model {

class PriorOutputCache {
 public:
  static constexpr int kChunkColumns = 16;
  static constexpr size_t kWays = 2;

  // `entries`: a power of two (or 0: nothing kept, every output computed). Memory is
  // (input_dim + output_dim) floats per entry, reserved on the first lookup.
  PriorOutputCache(SkillPriorNet* prior, int entries);

  // The prior's output (output_dim x B) for each column of `input` (input_dim x B), in
  // BatchNorm's evaluation mode.
  nn::Matrix Outputs(const nn::Matrix& input);

  void Clear();
  int entries() const { return entries_; }
  uint64_t hits() const { return hits_; }
  uint64_t misses() const { return misses_; }

 private:
  // The prior's outputs for columns `columns` of `input`, into the same columns of `out`.
  void Compute(const nn::Matrix& input, const std::vector<int>& columns, nn::Matrix* out);
  // The first slot of the state's set (ways_ slots).
  size_t Set(const float* column) const;

  SkillPriorNet* prior_;
  int entries_;
  int input_dim_, output_dim_;
  size_t ways_;                             // kWays, or 1 when entries is 1
  std::unique_ptr<float[]> keys_, values_;  // entries x input_dim, entries x output_dim
  std::vector<uint8_t> filled_;
  std::vector<uint8_t> older_;  // per set: the way filled longer ago
  uint64_t hits_ = 0, misses_ = 0;
};

}  // namespace spirl::model
