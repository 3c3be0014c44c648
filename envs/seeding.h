#pragma once
// Deterministic seed derivation: every environment, worker and layout draws its own random
// stream from a master seed and an index, so results do not depend on thread timing.

#include <cstdint>
#include <random>

namespace spirl::envs {

// SplitMix64 finaliser of (base, stream): well-mixed, distinct streams for distinct inputs.
inline uint64_t DeriveSeed(uint64_t base, uint64_t stream) {
  uint64_t z = base + 0x9e3779b97f4a7c15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Uniform integer in [0, n) from a 64-bit engine (n > 0); identical on every platform.
inline int UniformIndex(std::mt19937_64& rng, int n) {
  return static_cast<int>((static_cast<unsigned __int128>(rng()) * static_cast<uint64_t>(n)) >> 64);
}

// Uniform double in [0, 1) with 53 random bits; identical on every platform.
inline double UniformUnit(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

}  // namespace spirl::envs
