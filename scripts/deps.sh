#!/usr/bin/env bash
# Installs the Debian 12 packages cpdip needs, when missing, and web/'s npm
# packages (npm ci).
#   deps.sh            everything: the build, the tests, the benchmarks (the
#                      test command, and a plain CMake build of everything)
#   deps.sh --program  what the program and its report need, and no more (the
#                      README's first command)
# Idempotent: does nothing (and needs no network) when all are present.
set -euo pipefail

only_program=0
case "${1:-}" in
  "") ;;
  --program) only_program=1 ;;
  *) echo "usage: deps.sh [--program]" >&2; exit 2 ;;
esac

# the program: its compiler and build tools, and the libraries it links
packages=(
  cmake g++ pkg-config
  ninja-build                # the scripts' builds: Ninja keeps both cores busy across targets
  liblapack-dev              # LAPACK: the Riccati solvers' Schur forms
  libnlopt-cxx-dev           # Nelder-Mead simplex for the swing fit (eq 24), Sbplx for tune
  libceres-dev               # Ceres: identify's least squares over a logged run (automatic derivatives)
  coinor-libipopt-dev        # IPOPT (with MUMPS): the swing-up plan's collocation
  libboost-dev               # Boost.CRC (the log), Beast and Asio (the live view)
  libeigen3-dev libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libsleef-dev libxsimd-dev  # SIMD: SLEEF's vector sin/cos and xsimd's arithmetic for the batch lanes
  libmatio-dev               # matio: MATLAB's .mat files (trajectory.mat, lqr --mat, log export --mat)
  # the Python module (docs/python.md): pybind11, Debian's Python and numpy,
  # and what `pip install .` into a virtual environment uses (scripts/python.sh)
  pybind11-dev python3-dev python3-numpy python3-venv python3-pip python3-setuptools python3-wheel
)
# the tests, the benchmarks, and what the program runs for some commands
if [ "$only_program" = 0 ]; then
  packages+=(
    make                       # a plain `cmake -S . -B build` build (Make)
    libgtest-dev libgmock-dev  # the unit tests
    libbenchmark-dev           # cpdip_bench
    libslicot-dev zlib1g-dev   # the benchmarks' baselines: SLICOT's SB02OD, zlib's crc32
    libssl-dev                 # OpenSSL's BLAKE2SMAC: an outside reference of the firmware's MAC
    python3-scipy              # SciPy: an outside reference of the Riccati tests
    python3-pytest             # the Python module's tests (python/tests)
    python3-matplotlib jupyter-nbconvert python3-ipykernel python3-nbformat  # the notebook, executed by the tests
    octave                     # Octave loads the .mat files in the tests (octave-cli)
    octave-control             # Octave's dlqe: an outside reference of the Kalman filter's tests
    clang libclang-rt-14-dev   # the sanitizer build and libFuzzer; the generated C's second compiler
    gcc-arm-none-eabi libnewlib-arm-none-eabi  # the firmware and the generated controller for a Cortex-M4F
    qemu-system-arm            # the emulated Cortex-M4F (MPS2 AN386) the firmware's tests run on
    ngspice                    # the outside circuit simulator the SPICE tests run
    rt-tests                   # cyclictest, which cpdip rt-check measures beside its own timer
    gnuplot-nox librsvg2-bin   # cpdip plot: gnuplot draws the SVG, rsvg-convert the PNG
    chromium                   # the browser the report and plot tests load the pages in
    libopenmpi-dev openmpi-bin # MPI: roa, montecarlo and tune across ranks (mpirun); optional to the build
  )
fi
# Node.js and npm fetch web/'s packages (uPlot, embedded in the report page;
# playwright-core, pngjs and the Foxglove client for the tests): Debian's,
# unless a node and npm are already there
command -v node >/dev/null && command -v npm >/dev/null || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# web/node_modules from web/package-lock.json, unless what is asked for is
# already there and no older than the lock file (then no network is needed):
# uPlot alone for the program (npm ci --omit=dev), the tests' tools beside it
web_modules() {
  local web have=1
  web="$(cd "$(dirname "$0")/.." && pwd)/web"
  local need=("$web/node_modules/uplot/dist/uPlot.iife.min.js")
  if [ "$only_program" = 0 ]; then
    need+=("$web/node_modules/playwright-core/package.json" "$web/node_modules/pngjs/package.json"
           "$web/node_modules/ws/package.json" "$web/node_modules/@foxglove/ws-protocol/package.json")
  fi
  [ -f "$web/node_modules/.package-lock.json" ] || have=0
  [ "$web/package-lock.json" -nt "$web/node_modules/.package-lock.json" ] && have=0
  for f in "${need[@]}"; do [ -f "$f" ] || have=0; done
  [ "$have" = 1 ] && return 0
  if [ "$only_program" = 1 ]; then
    echo "deps.sh: npm ci --omit=dev in $web (uPlot, for the report page)"
    (cd "$web" && npm ci --omit=dev --no-audit --no-fund --loglevel=error)
  else
    echo "deps.sh: npm ci in $web"
    (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
  fi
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
# libceres-dev depends on ATLAS, whose alternatives (priority 35) would take
# libblas.so.3 and liblapack.so.3 over from the reference ones (10) for every
# program on the machine: what they point to is kept, and set back after
blas_alternatives=(libblas.so.3-x86_64-linux-gnu liblapack.so.3-x86_64-linux-gnu libblas.so-x86_64-linux-gnu
  liblapack.so-x86_64-linux-gnu)
declare -A blas_before=()
for a in "${blas_alternatives[@]}"; do
  blas_before[$a]="$(update-alternatives --query "$a" 2>/dev/null | sed -n 's/^Value: //p')"
done
if ! $sudo apt-get install -y --no-install-recommends "${missing[@]}"; then
  $sudo apt-get update
  $sudo apt-get install -y --no-install-recommends "${missing[@]}"
fi
for a in "${blas_alternatives[@]}"; do
  before="${blas_before[$a]}"
  now="$(update-alternatives --query "$a" 2>/dev/null | sed -n 's/^Value: //p')"
  if [ -n "$before" ] && [ "$now" != "$before" ]; then
    echo "deps.sh: $a back to $before (the install moved it to $now)"
    $sudo update-alternatives --set "$a" "$before"
  fi
done
web_modules
