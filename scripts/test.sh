#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test:
#   1. the Release build's CTest suite (unit, command-line, packaging and
#      browser tests, the Python module's pytest files, Octave on the .mat
#      files, the notebook executed);
#   2. the same suite built with AddressSanitizer + UndefinedBehaviorSanitizer;
#   3. the parsers under libFuzzer (clang): the rig file, the scenario file,
#      the network protocol's datagrams, their serial framing and the runtime
#      log's records, each
#      for a bounded time (CPDIP_FUZZ_SECONDS, default 5).
# Exits non-zero on the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
fuzz_seconds="${CPDIP_FUZZ_SECONDS:-5}"

# Ninja (scripts/configure.sh) and unity builds of the program and the tests
# (CPDIP_UNITY): the two builds below are most of this command's time
# ctest starts the tests it knows to be longest first, from the times of its
# last run in the build folder; a fresh one starts from tests/costs/ (the
# times of a measured run), so that no long test starts last and leaves one
# core idle at the end
seed_costs() {
  mkdir -p "$1/Testing/Temporary"
  [ -f "$1/Testing/Temporary/CTestCostData.txt" ] \
    || cp "tests/costs/$2.txt" "$1/Testing/Temporary/CTestCostData.txt"
}

echo "== 1/3 Release build and tests (at ${SECONDS} s) =="
# (the benchmarks are scripts/bench.sh's: nothing here runs them, and they
# are a minute of the budget; build/ is scripts/reproduce.sh's too, so what
# it built is not built again)
bash scripts/configure.sh build -DCMAKE_BUILD_TYPE=Release -DCPDIP_BUILD_TESTS=ON \
  -DCPDIP_BUILD_BENCH=OFF -DCPDIP_UNITY=ON
cmake --build build -j2
echo "-- build/ built (at ${SECONDS} s)"
# the Python module installed as users install it (pip into .venv; what
# build/ built is used, nothing compiled again): python.installed checks it
bash scripts/python.sh build
seed_costs build release
ctest --test-dir build --output-on-failure -j2 | tee build/ctest.log

echo "== 2/3 ASan+UBSan build and tests (at ${SECONDS} s) =="
# clang, -O1 -g1: what the sanitizers need (line tables for their reports) at
# a fraction of -O2 -g's compile time; clang's build also makes the libFuzzer
# targets of stage 3 (CPDIP_FUZZ_BESIDE), so one build serves both stages
CC=clang CXX=clang++ bash scripts/configure.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCPDIP_SANITIZE=ON -DCPDIP_UNITY=ON -DCPDIP_BUILD_TESTS=ON \
      -DCPDIP_BUILD_BENCH=OFF -DCPDIP_PACKAGE_TEST=OFF -DCPDIP_BROWSER_TESTS=OFF -DCPDIP_PYTHON=OFF
cmake --build build-asan -j2
echo "-- build-asan/ built (at ${SECONDS} s)"
# (simd.* are the Release suite's lockstep test again with the process capped
# at AVX2 and SSE2: the same code under the sanitizers as the default run;
# LogFit.TheTruthLiesInTheIntervalsWithFig7sNoise and the coverage test's 20
# seeded fits are the quantised run's fit again on noisier data, the same
# code, minutes under the sanitizers)
# (the sanitizers' options, and Open MPI's own leaks suppressed by library
# name: scripts/sanitizer-env.sh)
seed_costs build-asan asan
(source scripts/sanitizer-env.sh && ctest --test-dir build-asan --output-on-failure -j2 \
  -E '^simd\.|^LogFit\.(TheTruthLiesInTheIntervalsWithFig7sNoise|TheIntervalsHoldTheTruthAbout95PercentOfTheTime)$') \
  | tee build-asan/ctest.log

echo "== 3/3 libFuzzer on five parsers (${fuzz_seconds} s each; at ${SECONDS} s) =="
for target in rig_file scenario_file datagram framing log; do
  case "$target" in
    rig_file) corpus=fuzz/corpus ;;
    *) corpus=fuzz/${target}_corpus ;;
  esac
  max_len=4096
  [ "$target" = log ] && max_len=16384  # a seed log's header record is several kB
  mkdir -p "build-asan/corpus-$target"
  build-asan/fuzz/${target}_fuzz -max_total_time="$fuzz_seconds" -max_len="$max_len" -timeout=10 \
    -print_final_stats=1 "build-asan/corpus-$target" "$corpus" 2>"build-asan/fuzz-$target.log" \
    || { tail -n 60 "build-asan/fuzz-$target.log"; echo "fuzz: the $target parser crashed (see above)"; exit 1; }
  grep -E "^stat::number_of_executed_units" "build-asan/fuzz-$target.log" || true
  echo "fuzz: $target: no crash in ${fuzz_seconds} s"
done

# one closing line over all three stages, each fuzz target counted as one
# (set -o pipefail stopped us on any failure)
count() { sed -n 's/.* tests failed out of \([0-9]*\).*/\1/p' "$1" | tail -n 1; }
total=$(( $(count build/ctest.log) + $(count build-asan/ctest.log) + 5 ))
echo "all: ${total} passed, 0 failed (in ${SECONDS} s)"
