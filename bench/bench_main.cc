// spirl_bench entry point: applies the process-wide malloc tuning every spirl binary uses,
// then runs the registered Google Benchmarks (use --benchmark_format=json).
#include <benchmark/benchmark.h>

#include "common/malloc_tuning.h"

int main(int argc, char** argv) {
  spirl::TuneMallocForNumerics();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
