#!/usr/bin/env bash
# Builds (Release) and runs the benchmarks, cpdip_bench (Google Benchmark);
# extra arguments go to it, e.g. --benchmark_filter='ClosedLoop10s'.
# Ratios against the baselines measured in the same run are what to read
# (docs/testing.md): this machine's noise moves both alike.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
bash scripts/configure.sh build -DCMAKE_BUILD_TYPE=Release -DCPDIP_UNITY=ON -DCPDIP_BUILD_BENCH=ON
cmake --build build -j2 --target cpdip_bench
exec build/bench/cpdip_bench "$@"
