#include "common/nn/random.h"

#include <algorithm>
#include <sstream>

#include "common/nn/box_muller.h"

namespace spirl::nn {

uint64_t MixSeed(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

Rng Rng::Fork(std::string_view component) const {
  uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a of the name
  for (char c : component) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  return Fork(h);
}

double Rng::Uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

float Rng::Uniform(float lo, float hi) { return lo + static_cast<float>(Uniform01()) * (hi - lo); }

double Rng::Normal() {
  if (has_cached_normal_) {
    has_cached_normal_ = false;
    return cached_normal_;
  }
  double u1 = Uniform01();
  while (u1 <= 0.0) u1 = Uniform01();
  const double u2 = Uniform01();
  double c;
  BoxMuller(&u1, &u2, &c, &cached_normal_, 1);  // one pair: the scalar libm path
  has_cached_normal_ = true;
  return c;
}

int Rng::UniformInt(int lo, int hi) {
  const uint64_t range = static_cast<uint64_t>(static_cast<int64_t>(hi) - lo) + 1;
  const uint64_t limit = UINT64_MAX - UINT64_MAX % range;
  uint64_t x = engine_();
  while (x >= limit) x = engine_();
  return lo + static_cast<int>(x % range);
}

Matrix Rng::NormalMatrix(int rows, int cols) {
  Matrix m(rows, cols);
  float* out = m.data();
  const Eigen::Index n = m.size();
  Eigen::Index i = 0;
  if (n > 0 && has_cached_normal_) {
    out[i++] = static_cast<float>(cached_normal_);
    has_cached_normal_ = false;
  }
  // The uniforms in the order Normal() draws them, transformed a block at a time: the same
  // numbers as n calls of Normal(), much faster.
  constexpr size_t kBlock = 64;
  double u1[kBlock], u2[kBlock], c[kBlock], s[kBlock];
  while (i < n) {
    const size_t pairs = std::min(kBlock, static_cast<size_t>((n - i + 1) / 2));
    for (size_t k = 0; k < pairs; ++k) {
      u1[k] = Uniform01();
      while (u1[k] <= 0.0) u1[k] = Uniform01();
      u2[k] = Uniform01();
    }
    BoxMuller(u1, u2, c, s, pairs);
    for (size_t k = 0; k < pairs; ++k) {
      out[i++] = static_cast<float>(c[k]);
      if (i < n) {
        out[i++] = static_cast<float>(s[k]);
      } else {
        // Kept as a double for Normal(): the scalar path, as Normal() computes it, to the
        // last bit.
        double unused;
        BoxMuller(&u1[k], &u2[k], &unused, &cached_normal_, 1);
        has_cached_normal_ = true;
      }
    }
  }
  return m;
}

Matrix Rng::UniformMatrix(int rows, int cols, float lo, float hi) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = Uniform(lo, hi);
  return m;
}

std::string Rng::SaveState() const {
  std::ostringstream os;
  os << seed_ << ' ' << has_cached_normal_ << ' ';
  os.precision(17);
  os << cached_normal_ << ' ' << engine_;
  return os.str();
}

bool Rng::LoadState(const std::string& state) {
  std::istringstream is(state);
  uint64_t seed;
  bool cached;
  double normal;
  std::mt19937_64 engine;
  if (!(is >> seed >> cached >> normal >> engine)) return false;
  seed_ = seed;
  has_cached_normal_ = cached;
  cached_normal_ = normal;
  engine_ = engine;
  return true;
}

}  // namespace spirl::nn
