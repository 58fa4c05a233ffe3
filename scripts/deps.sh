#!/usr/bin/env bash
# Installs the Debian 12 packages cpdip builds and tests with, when missing,
# and web/'s npm packages (npm ci).
# Idempotent: does nothing (and needs no network) when all are present.
set -euo pipefail

packages=(
  cmake make g++ pkg-config
  ninja-build                # the scripts' builds: Ninja keeps both cores busy across targets
  liblapack-dev libslicot-dev python3-scipy
  libnlopt-cxx-dev           # Nelder-Mead simplex for the swing fit (eq 24)
  libboost-dev               # Boost.CRC: CRC-32 of the network protocol, CRC-32C of the log
  libeigen3-dev libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  zlib1g-dev                 # zlib's crc32: the baseline of the protocol's CRC benchmark
  clang libclang-rt-14-dev   # libFuzzer for the rig-file fuzz target
  ngspice                    # the outside circuit simulator the SPICE tests run
  rt-tests                   # cyclictest, which cpdip rt-check measures beside its own timer
  gnuplot-nox librsvg2-bin   # cpdip plot: gnuplot draws the SVG, rsvg-convert the PNG
  chromium                   # the browser the report and plot tests load the pages in
  libsleef-dev libxsimd-dev  # SIMD: SLEEF's vector sin/cos and xsimd's arithmetic for the batch lanes
  libopenmpi-dev openmpi-bin # MPI: roa, montecarlo and tune across ranks (mpirun); optional to the build
)
# Node.js and npm fetch web/'s packages (uPlot, embedded in the report page;
# playwright-core and pngjs for the browser tests): Debian's, unless a node
# and npm are already there
command -v node >/dev/null && command -v npm >/dev/null || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# web/node_modules from web/package-lock.json, unless it is already there
# and no older than the lock file (then no network is needed)
web_modules() {
  local web
  web="$(cd "$(dirname "$0")/.." && pwd)/web"
  if [ -f "$web/node_modules/.package-lock.json" ] && [ -f "$web/node_modules/uplot/dist/uPlot.iife.min.js" ] \
     && [ ! "$web/package-lock.json" -nt "$web/node_modules/.package-lock.json" ]; then
    return 0
  fi
  echo "deps.sh: npm ci in $web"
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
}

if [ ${#missing[@]} -eq 0 ]; then
  web_modules
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "deps.sh: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
echo "deps.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
if ! $sudo apt-get install -y --no-install-recommends "${missing[@]}"; then
  $sudo apt-get update
  $sudo apt-get install -y --no-install-recommends "${missing[@]}"
fi
web_modules
