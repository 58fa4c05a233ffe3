#!/usr/bin/env bash
# Configures a build directory for the README's scripts with Ninja, which,
# unlike Make, compiles a target's sources while the libraries it links are
# still being built (both cores stay busy from the first file to the last).
#   configure.sh DIR [CMAKE ARGS...]
# A directory configured before with another generator (plain `cmake`, Make)
# is re-configured from its sources: CMake refuses to switch in place.
set -euo pipefail
dir=${1:?usage: configure.sh DIR [CMAKE ARGS...]}
shift
if [ -f "$dir/CMakeCache.txt" ] && ! grep -qx 'CMAKE_GENERATOR:INTERNAL=Ninja' "$dir/CMakeCache.txt"; then
  echo "configure.sh: $dir was configured for another generator: configuring it again for Ninja"
  rm -rf "$dir/CMakeCache.txt" "$dir/CMakeFiles"
fi
cmake -G Ninja -S "$(dirname "$0")/.." -B "$dir" "$@" >/dev/null
