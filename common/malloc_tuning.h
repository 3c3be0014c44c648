#pragma once
// Process-wide allocator tuning. glibc trims and re-faults Eigen's GEMM packing buffers on
// every product (~4x slower float32 GEMM); raising both the mmap and trim thresholds stops
// that. Call once at the start of every binary (the spirl main, tests, benchmarks).

namespace spirl {

// Idempotent and thread-safe; returns true when the thresholds were applied.
bool TuneMallocForNumerics();

// For a server holding network messages instead (the replay daemon): buffers of 1 MiB and
// more are mapped and unmapped on free, and the heap is trimmed beyond 8 MiB, so memory
// taken by a burst of large messages goes back to the system. Overrides the numerics tuning;
// call at the start of such a process. Returns true when applied.
bool TuneMallocForServing();

}  // namespace spirl
