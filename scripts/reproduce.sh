#!/usr/bin/env bash
# The main job: install what is missing, build (Release), and run
# `cpdip reproduce` on the built-in default rig. Extra arguments go to it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j2
exec build/apps/cpdip/cpdip reproduce "$@"
