#pragma once
// Rng: a seeded random stream per component. Uses std::mt19937_64 (its output is fixed by
// the standard) with our own uniform/normal transforms, so a seed gives the same numbers on
// every platform and library version. Not thread-safe: one Rng per thread/component.

#include <cstdint>
#include <random>
#include <string>
#include <string_view>

#include "common/nn/tensor.h"

namespace spirl::nn {

// Mixes a 64-bit value (SplitMix64 finaliser); used to derive independent seeds.
uint64_t MixSeed(uint64_t x);

// A reproducible random stream.
class Rng {
 public:
  explicit Rng(uint64_t seed = 0) : seed_(seed), engine_(MixSeed(seed)) {}

  // An independent child stream for a named component (same parent seed + name -> same stream).
  Rng Fork(std::string_view component) const;
  Rng Fork(uint64_t stream) const {
    return Rng(MixSeed(seed_ ^ MixSeed(stream + 0x9e3779b97f4a7c15ULL)));
  }

  uint64_t NextU64() { return engine_(); }
  double Uniform01();                 // [0, 1)
  float Uniform(float lo, float hi);  // [lo, hi)
  double Normal();                    // standard normal (Box-Muller, cached pair)
  int UniformInt(int lo, int hi);     // inclusive range, unbiased
  Matrix NormalMatrix(int rows, int cols);
  Matrix UniformMatrix(int rows, int cols, float lo, float hi);

  // Full state, for exact resume (engine state text + cached normal).
  std::string SaveState() const;
  bool LoadState(const std::string& state);

 private:
  uint64_t seed_;
  std::mt19937_64 engine_;
  bool has_cached_normal_ = false;
  double cached_normal_ = 0.0;
};

}  // namespace spirl::nn
