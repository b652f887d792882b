// The main() of the benchmark binaries: the process set-up of the project's
// programs (see retain_freed_memory), then Google Benchmark.
#include <benchmark/benchmark.h>

#include "autodiff/tape.h"

int main(int argc, char** argv) {
  slv::retain_freed_memory();
  slv::share_one_malloc_arena();  // as slv-train, for the training step's parts
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
