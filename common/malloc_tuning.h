#pragma once
// Process-wide allocator tuning. glibc trims and re-faults Eigen's GEMM packing buffers on
// every product (~4x slower float32 GEMM); raising both the mmap and trim thresholds stops
// that. Call once at the start of every binary (the spirl main, tests, benchmarks).

namespace spirl {

// Idempotent and thread-safe; returns true when the thresholds were applied.
bool TuneMallocForNumerics();

}  // namespace spirl
