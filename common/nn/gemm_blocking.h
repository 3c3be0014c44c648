#pragma once
// Machine-independent matrix-product rounding. Eigen sizes the blocks of its matrix products
// from the L1/L2/L3 cache sizes that CPUID reports when the process starts, and the depth
// block (kc, from the L1 size) decides where each dot product's running sum is cut and added
// to the result. So one binary rounds differently on machines whose caches differ: a 48 KiB
// L1 instead of a 32 KiB one changes the pretrained skill prior (docs/architecture.md,
// "Reproducibility"). FixGemmBlocking gives Eigen fixed sizes instead, so that a run's numbers
// depend on the build (its instruction set) and the inputs, not on the machine.

#include <cstddef>
#include <optional>
#include <string>

namespace spirl::nn {

// The cache sizes every spirl process gives Eigen, in bytes: the L1 and L2 of the 2-core AMD
// EPYC machines this project measures on (also Intel's before Ice Lake); Eigen reads the L3
// only as "present" on one thread.
inline constexpr std::ptrdiff_t kGemmL1Bytes = 32 << 10;
inline constexpr std::ptrdiff_t kGemmL2Bytes = 1 << 20;
inline constexpr std::ptrdiff_t kGemmL3Bytes = 32 << 20;

// The environment variable that overrides the L1 size, to reproduce a run made before the
// sizes were fixed on a machine with another L1 (e.g. 49152 for a 48 KiB one).
inline constexpr char kGemmL1Variable[] = "SPIRL_GEMM_L1_BYTES";

// The L1 size for the variable's value: kGemmL1Bytes when unset (null); the value when it is
// a whole number of bytes in [4096, 16 MiB]; otherwise nullopt, with *error naming it.
std::optional<std::ptrdiff_t> GemmL1BytesFor(const char* value, std::string* error);

// Sets Eigen's cache sizes: the L1 from SPIRL_GEMM_L1_BYTES (aborts naming a bad value), the
// rest the constants above; after Eigen::setCpuCacheSizes it restores the fixed sizes. Not
// while another thread runs a product.
void ApplyFixedGemmBlocking();

// ApplyFixedGemmBlocking once per process; later calls do nothing (no write, so any thread
// may call it). Applied before main() in every binary that links spirl_common, and called by
// every Tape so that no numerical binary can leave this file out. Returns true.
bool FixGemmBlocking();

}  // namespace spirl::nn
