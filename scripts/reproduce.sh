#!/usr/bin/env bash
# The main job: install what the program needs when it is missing, build the
# program alone (Release; not the tests, not the benchmarks), and run
# `cpdip reproduce` on the built-in default rig (extra arguments go to it),
# then write the same pipeline as figures in build/report/report.html, and
# install the Python module into .venv.
# (scripts/test.sh builds and runs the tests in the same build directory,
# reusing what this built; scripts/bench.sh the benchmarks.)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh --program
# the test command's configuration of build/ (Ninja, unity builds), with the
# tests and the benchmarks left out: the first result sooner
bash scripts/configure.sh build -DCMAKE_BUILD_TYPE=Release -DCPDIP_UNITY=ON \
  -DCPDIP_BUILD_TESTS=OFF -DCPDIP_BUILD_BENCH=OFF
cmake --build build -j2 --target cpdip_cli
build/apps/cpdip/cpdip reproduce "$@"
# the same pipeline as figures: build/report/report.html, offline in any browser
build/apps/cpdip/cpdip report --out build/report
# the Python module, built beside the program and installed as Python users
# install it: pip into .venv (docs/python.md; `source .venv/bin/activate`)
cmake --build build -j2 --target cpdip_python
bash scripts/python.sh build
