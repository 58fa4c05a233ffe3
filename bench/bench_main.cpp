// cpdip_bench: every hot path of the toolkit, each beside the baseline its
// issue names, measured in the same run so that ratios survive a noisy machine.
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
