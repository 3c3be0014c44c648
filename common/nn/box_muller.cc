#include "common/nn/box_muller.h"

#include <cmath>
#include <numbers>

#ifdef __AVX2__
#include <immintrin.h>

// glibc's libmvec, AVX2 variants (the names follow the x86-64 vector function ABI).
extern "C" __m256d _ZGVdN4v_log(__m256d);
extern "C" __m256d _ZGVdN4v_cos(__m256d);
extern "C" __m256d _ZGVdN4v_sin(__m256d);
#endif

namespace spirl::nn {

void BoxMuller(const double* u1, const double* u2, double* cos_out, double* sin_out, size_t n) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  size_t i = 0;
#ifdef __AVX2__
  const __m256d minus_two = _mm256_set1_pd(-2.0), two_pi = _mm256_set1_pd(kTwoPi);
  for (; i + 4 <= n; i += 4) {
    const __m256d r =
        _mm256_sqrt_pd(_mm256_mul_pd(minus_two, _ZGVdN4v_log(_mm256_loadu_pd(u1 + i))));
    const __m256d t = _mm256_mul_pd(two_pi, _mm256_loadu_pd(u2 + i));
    _mm256_storeu_pd(cos_out + i, _mm256_mul_pd(r, _ZGVdN4v_cos(t)));
    _mm256_storeu_pd(sin_out + i, _mm256_mul_pd(r, _ZGVdN4v_sin(t)));
  }
#endif
  for (; i < n; ++i) {
    const double r = std::sqrt(-2.0 * std::log(u1[i]));
    const double t = kTwoPi * u2[i];
    cos_out[i] = r * std::cos(t);
    sin_out[i] = r * std::sin(t);
  }
}

}  // namespace spirl::nn
