#!/usr/bin/env bash
# The stress check of the wall-clock tests (CTest label `wallclock`: the
# real-time runtime's, the live view's, the browser's, MPI's and Ctrl-C's):
# N rounds in a row with the machine loaded by a CPU hog on every core at
# normal priority, every failure reported with its round. It builds nothing:
# run scripts/test.sh (or build the tests) first.
#   stress.sh [-n ROUNDS] [BUILD_DIR]      defaults: 10 rounds of build/
#   stress.sh -n 10 build-asan             the sanitizer build (its env set)
# Exits 1 if any test failed in any round; the logs are in BUILD_DIR/stress/.
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=10
while getopts "n:" opt; do
  case "$opt" in
    n) rounds=$OPTARG ;;
    *) echo "usage: stress.sh [-n ROUNDS] [BUILD_DIR]" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
dir=${1:-build}
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || { echo "stress.sh: -n $rounds: expected a whole number >= 1" >&2; exit 2; }
[ -f "$dir/CTestTestfile.cmake" ] || { echo "stress.sh: $dir: no CTest tests there (build the tests first: scripts/test.sh)" >&2; exit 2; }
# a build of another revision than the source's fails the version test every
# round: say so now instead
cli="$dir/apps/cpdip/cpdip"
head=$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
if [ -x "$cli" ] && [ "$head" != unknown ]; then
  built=$("$cli" --version)
  case "$built" in
    *"(revision $head"*) ;;
    *) echo "stress.sh: $dir holds '$built', the source is at $head: rebuild first (cmake --build $dir -j2)" >&2
       exit 2 ;;
  esac
fi
if grep -q '^CPDIP_SANITIZE:BOOL=ON' "$dir/CMakeCache.txt"; then
  source scripts/sanitizer-env.sh
fi
count=$(ctest --test-dir "$dir" -L wallclock -N | sed -n 's/^Total Tests: //p')
[ "${count:-0}" -gt 0 ] || { echo "stress.sh: $dir has no test labelled wallclock" >&2; exit 2; }

# the load: a busy loop per core, at normal priority, for as long as we run
hogs=()
cleanup() { [ ${#hogs[@]} -gt 0 ] && kill "${hogs[@]}" 2>/dev/null; wait 2>/dev/null || true; }
trap cleanup EXIT
cores=$(nproc)
for _ in $(seq "$cores"); do
  bash -c 'while :; do :; done' &
  hogs+=($!)
done
echo "stress: $count wall-clock tests of $dir, $rounds rounds, $cores CPU hogs ($(date -u +%H:%M:%S))"

mkdir -p "$dir/stress"
failures=()
start=$SECONDS
for r in $(seq "$rounds"); do
  log="$dir/stress/round-$r.log"
  t=$SECONDS
  if ctest --test-dir "$dir" -L wallclock -j2 -V >"$log" 2>&1; then
    echo "round $r/$rounds: $count passed in $((SECONDS - t)) s"
  else
    failed=$(sed -n '/The following tests FAILED:/,$p' "$log" | sed -n 's/^[[:space:]]*[0-9]* - \(.*\)$/\1/p')
    [ -n "$failed" ] || failed="(ctest failed; see $log)"
    echo "round $r/$rounds: FAILED in $((SECONDS - t)) s: $(echo "$failed" | paste -sd';' -) ($log)"
    while IFS= read -r f; do failures+=("round $r: $f"); done <<<"$failed"
  fi
  # a run retried because the machine's timing explained its first end
  retries=$(grep -c '\[ RETRY    \]' "$log" || true)
  [ "$retries" -gt 0 ] && echo "  ($retries retried once: $(grep -h -o 'because .*' "$log" | head -3 | paste -sd'|' -))"
done
echo "stress: $rounds rounds of $count tests in $((SECONDS - start)) s under $cores CPU hogs: ${#failures[@]} failure(s)"
for f in "${failures[@]}"; do echo "  $f"; done
[ ${#failures[@]} -eq 0 ]
