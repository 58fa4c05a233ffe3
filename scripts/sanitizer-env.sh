# Sourced by scripts/test.sh and scripts/stress.sh before they run the
# sanitizer build's tests: abort on the first report, leaks included, with
# stacks; Open MPI's own leaks (the ranks of mpi.same_answer) suppressed, by
# library name only (tests/lsan_openmpi.supp).
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions="$root/tests/lsan_openmpi.supp"
unset root
