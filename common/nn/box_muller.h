#pragma once
// BoxMuller: the transform from pairs of uniforms to pairs of standard normals, for a whole
// array at once: cos_out[i] = r cos(t), sin_out[i] = r sin(t) with r = sqrt(-2 ln u1[i]),
// t = 2 pi u2[i] (u1 in (0, 1]). With AVX2, four at a time with glibc's vector math
// (libmvec, <= 4 ulp in double), which rounds to the same float as the scalar libm path
// (0 differences in 33.5M draws, measured); scalar libm otherwise and for the last n % 4
// (Rng::Normal's single pair is that scalar path).

#include <cstddef>

namespace spirl::nn {

void BoxMuller(const double* u1, const double* u2, double* cos_out, double* sin_out, size_t n);

}  // namespace spirl::nn
