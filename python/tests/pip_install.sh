#!/usr/bin/env bash
# `pip install .` as a Python user on Debian 12 does it: a fresh virtual
# environment with --system-site-packages (the system Python is externally
# managed), nothing fetched (--no-build-isolation --no-index), then the module
# imported from another folder. setup.py builds the extension in BUILD_DIR
# (CPDIP_CMAKE_BUILD_DIR), which CTest has built already: nothing recompiles.
#   pip_install.sh SOURCE_DIR BUILD_DIR PYTHON
set -euo pipefail
src=$1 build=$2 python=$3
venv="$build/pip-test-venv"
rm -rf "$venv"
"$python" -m venv --system-site-packages "$venv"
CPDIP_CMAKE_BUILD_DIR="$build" "$venv/bin/python" -m pip install --quiet --no-build-isolation \
  --no-index --no-deps --disable-pip-version-check "$src"
where=$(mktemp -d)
trap 'rm -rf "$where"' EXIT
cd "$where"
out=$("$venv/bin/python" -c 'import cpdip; print(cpdip.__file__); print(cpdip.Rig())')
file=$(printf '%s\n' "$out" | head -n 1)
case "$file" in
  "$venv"/*) ;;
  *) echo "FAIL: cpdip imported from $file, not from the environment $venv"; exit 1 ;;
esac
printf '%s\n' "$out" | grep -q "^gravity = 9.80665$" || { echo "FAIL: print(cpdip.Rig()):"; echo "$out"; exit 1; }
# the stubs and the marker for type checkers are installed beside the module
for f in py.typed __init__.pyi _cpdip.pyi; do
  [ -f "$(dirname "$file")/$f" ] || { echo "FAIL: $f not installed"; exit 1; }
done
"$venv/bin/python" -c 'import cpdip; r = cpdip.simulate("fig6", duration=1); assert r.state.shape == (1001, 6), r.state.shape; print("simulate:", r)'
# and the one the README's commands made, when they have (scripts/python.sh)
if [ -x "$src/.venv/bin/python" ]; then
  "$src/.venv/bin/python" -c 'import cpdip; print("the README'"'"'s .venv:", cpdip.__version__)'
fi
echo "pip install: ok ($file)"
