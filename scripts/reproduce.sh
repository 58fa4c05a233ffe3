#!/usr/bin/env bash
# The main job: install what is missing, build (Release), and run
# `cpdip reproduce` on the built-in default rig (extra arguments go to it),
# then writes the same pipeline as figures in build/report/report.html.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
bash scripts/configure.sh build -DCMAKE_BUILD_TYPE=Release -DCPDIP_BUILD_BENCH=ON
cmake --build build -j2
build/apps/cpdip/cpdip reproduce "$@"
# the same pipeline as figures: build/report/report.html, offline in any browser
build/apps/cpdip/cpdip report --out build/report
