#!/usr/bin/env bash
# Issue 15: `mpirun -np 2 cpdip roa|montecarlo|tune` gives bit for bit the
# JSON of one process, and really splits the runs over the two ranks.
#   same_answer.sh CPDIP MPIEXEC OUT_DIR
set -euo pipefail
cli=$1 mpiexec=$2 out=$3
mkdir -p "$out"
flags=(--oversubscribe -np 2)
[ "$(id -u)" = 0 ] && flags+=(--allow-run-as-root)  # as root (CI), Open MPI wants to be told
# containers without ptrace: shared memory without the single-copy mechanism
export OMPI_MCA_btl_vader_single_copy_mechanism=none
# under the sanitizers: Open MPI's plugins stay loaded and malloc's stacks are
# unwound in full, so that every leak of Open MPI's is named by its library
# (tests/lsan_openmpi.supp suppresses those, and only those)
export OMPI_MCA_mca_base_component_disable_dlclose=1 PMIX_MCA_mca_base_component_disable_dlclose=1
[ -n "${ASAN_OPTIONS:-}" ] && export ASAN_OPTIONS="$ASAN_OPTIONS:fast_unwind_on_malloc=0"
fail=0
check() {
  local name=$1; shift
  "$cli" "$@" --json >"$out/$name.one.json"
  timeout 300 "$mpiexec" "${flags[@]}" "$cli" "$@" --json >"$out/$name.mpi.json"
  if cmp -s "$out/$name.one.json" "$out/$name.mpi.json"; then
    echo "ok: $name: the same $(wc -c <"$out/$name.one.json") bytes of JSON from 1 and 2 ranks"
  else
    echo "FAIL: $name: 1 and 2 ranks differ:"; diff "$out/$name.one.json" "$out/$name.mpi.json" | head -20
    fail=1
  fi
}
# (short horizons and loose tolerances: the sanitizer stage runs this too, and
# a split that differs shows in any run, long or short)
check ray roa --preset fig3 --ideal --ray=0,-0.3,0.5,0,0,0 --horizon 3 --tolerance 0.01
check plane roa --preset fig6 --plane th1,th2 --range -0.2:0.2,-0.1:0.1 --grid 9,5 --horizon 3
check montecarlo montecarlo --preset fig6 --samples 24 --uncertainty cart.mass=0.3,link2.com=0.2 \
  --horizon 3 --seed 5
check tune tune --preset fig6 --budget 3 --ray=0,-0.3,0.5,0,0,0 --horizon 3 --tolerance 0.05
# the runs were split: each rank says so in the text output (rank 0 prints)
text=$(timeout 300 "$mpiexec" "${flags[@]}" "$cli" roa --preset fig3 --ideal --horizon 3 --tolerance 0.01)
if grep -q "split over 2 MPI ranks" <<<"$text"; then
  echo "ok: the text output says the runs were split over 2 ranks"
else
  echo "FAIL: no 'split over 2 MPI ranks' in:"; echo "$text"; fail=1
fi
exit $fail
