#pragma once
// The x86 extensions a build may be compiled for and the CPU is asked about at start-up
// (cli/cpu_guard.cc): every extension that both GCC's and clang's __builtin_cpu_supports
// can name. X(bit, name, macro): the bit in kBuildCpuFeatures, the name
// __builtin_cpu_supports takes, the macro the compiler defines when the build may use it.

#include <cstdint>

#define SPIRL_CPU_FEATURES(X)                   \
  X(0, "popcnt", __POPCNT__)                    \
  X(1, "sse3", __SSE3__)                        \
  X(2, "ssse3", __SSSE3__)                      \
  X(3, "sse4.1", __SSE4_1__)                    \
  X(4, "sse4.2", __SSE4_2__)                    \
  X(5, "sse4a", __SSE4A__)                      \
  X(6, "avx", __AVX__)                          \
  X(7, "avx2", __AVX2__)                        \
  X(8, "fma", __FMA__)                          \
  X(9, "bmi", __BMI__)                          \
  X(10, "bmi2", __BMI2__)                       \
  X(11, "aes", __AES__)                         \
  X(12, "pclmul", __PCLMUL__)                   \
  X(13, "avx512f", __AVX512F__)                 \
  X(14, "avx512vl", __AVX512VL__)               \
  X(15, "avx512bw", __AVX512BW__)               \
  X(16, "avx512dq", __AVX512DQ__)               \
  X(17, "avx512cd", __AVX512CD__)               \
  X(18, "avx512vbmi", __AVX512VBMI__)           \
  X(19, "avx512vbmi2", __AVX512VBMI2__)         \
  X(20, "avx512ifma", __AVX512IFMA__)           \
  X(21, "avx512vnni", __AVX512VNNI__)           \
  X(22, "avx512bitalg", __AVX512BITALG__)       \
  X(23, "avx512vpopcntdq", __AVX512VPOPCNTDQ__) \
  X(24, "avx512bf16", __AVX512BF16__)           \
  X(25, "gfni", __GFNI__)                       \
  X(26, "vpclmulqdq", __VPCLMULQDQ__)

namespace spirl::cli {

// Bit i set: the build's code may use extension i of SPIRL_CPU_FEATURES. Defined in
// cpu_features.cc, which is compiled with the build's -march; it is data, not code, so the
// guard can read it on any CPU.
extern const uint32_t kBuildCpuFeatures;

}  // namespace spirl::cli
