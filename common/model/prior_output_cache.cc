#include "common/model/prior_output_cache.h"

#include <algorithm>
#include <cstring>

#include "common/nn/tape.h"
#include "common/status.h"

namespace spirl::model {

PriorOutputCache::PriorOutputCache(SkillPriorNet* prior, int entries)
    : prior_(prior),
      entries_(entries),
      input_dim_(prior->input_dim()),
      output_dim_(prior->output_dim()),
      ways_(std::min(kWays, static_cast<size_t>(std::max(entries, 1)))) {
  SPIRL_CHECK(entries >= 0 && (entries & (entries - 1)) == 0,
              "prior cache entries must be 0 or a power of two");
}

void PriorOutputCache::Clear() {
  keys_.reset();
  values_.reset();
  filled_.clear();
  older_.clear();
}

size_t PriorOutputCache::Set(const float* column) const {
  uint64_t h = 0x9e3779b97f4a7c15ULL;
  for (int i = 0; i < input_dim_; ++i) {
    uint32_t bits;
    std::memcpy(&bits, column + i, sizeof bits);
    h = (h ^ bits) * 0xff51afd7ed558ccdULL;
    h ^= h >> 29;
  }
  return (static_cast<size_t>(h) & static_cast<size_t>(entries_ - 1)) & ~(ways_ - 1);
}

void PriorOutputCache::Compute(const nn::Matrix& input, const std::vector<int>& columns,
                               nn::Matrix* out) {
  for (size_t first = 0; first < columns.size(); first += kChunkColumns) {
    const size_t n = std::min(columns.size() - first, static_cast<size_t>(kChunkColumns));
    nn::Matrix chunk = nn::Matrix::Zero(input_dim_, kChunkColumns);
    for (size_t j = 0; j < n; ++j)
      chunk.col(static_cast<Eigen::Index>(j)) = input.col(columns[first + j]);
    nn::Tape tape;
    const nn::Matrix& y = prior_->Output(tape, tape.Constant(std::move(chunk)), false).value();
    for (size_t j = 0; j < n; ++j)
      out->col(columns[first + j]) = y.col(static_cast<Eigen::Index>(j));
  }
}

nn::Matrix PriorOutputCache::Outputs(const nn::Matrix& input) {
  SPIRL_CHECK(input.rows() == input_dim_, "prior cache input has the wrong number of rows");
  nn::Matrix out(output_dim_, input.cols());
  std::vector<int> missing;
  if (entries_ == 0) {
    for (int j = 0; j < input.cols(); ++j) missing.push_back(j);
    misses_ += missing.size();
    Compute(input, missing, &out);
    return out;
  }
  if (keys_ == nullptr) {
    keys_.reset(new float[static_cast<size_t>(entries_) * input_dim_]);
    values_.reset(new float[static_cast<size_t>(entries_) * output_dim_]);
    filled_.assign(static_cast<size_t>(entries_), 0);
    older_.assign(static_cast<size_t>(entries_) / ways_, 0);
  }
  // Two ways per set: a state may sit in either slot of its set; a new state takes an empty
  // slot, else the one filled longer ago.
  std::vector<size_t> sets(static_cast<size_t>(input.cols()));
  for (int j = 0; j < input.cols(); ++j) {
    const float* column = input.col(j).data();
    const size_t set = sets[static_cast<size_t>(j)] = Set(column);
    bool hit = false;
    for (size_t slot = set; slot < set + ways_ && !hit; ++slot) {
      if (filled_[slot] &&
          std::memcmp(keys_.get() + slot * input_dim_, column, sizeof(float) * input_dim_) == 0) {
        std::memcpy(out.col(j).data(), values_.get() + slot * output_dim_,
                    sizeof(float) * output_dim_);
        hit = true;
      }
    }
    if (hit) {
      ++hits_;
    } else {
      missing.push_back(j);
    }
  }
  misses_ += missing.size();
  Compute(input, missing, &out);
  for (int j : missing) {
    const size_t set = sets[static_cast<size_t>(j)];
    size_t slot = set + older_[set / ways_];
    for (size_t s = set; s < set + ways_; ++s) {
      if (!filled_[s]) {
        slot = s;
        break;
      }
    }
    if (ways_ > 1) older_[set / ways_] = static_cast<uint8_t>(slot == set ? 1 : 0);
    std::memcpy(keys_.get() + slot * input_dim_, input.col(j).data(), sizeof(float) * input_dim_);
    std::memcpy(values_.get() + slot * output_dim_, out.col(j).data(), sizeof(float) * output_dim_);
    filled_[slot] = 1;
  }
  return out;
}

}  // namespace spirl::model
