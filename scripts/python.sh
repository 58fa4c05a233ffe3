#!/usr/bin/env bash
# The Python module installed as Python users install it (docs/python.md):
# a virtual environment .venv made with Debian's python3 and
# --system-site-packages (Debian's system Python is externally managed; the
# environment sees Debian's numpy, SciPy and matplotlib), and `pip install .`
# into it with nothing fetched (--no-build-isolation --no-index). setup.py
# builds the extension in build/ (CPDIP_CMAKE_BUILD_DIR), where the README's
# commands have built the library, so nothing is compiled twice.
#   python.sh [BUILD_DIR]   (default build)
# Afterwards: `source .venv/bin/activate`, then `python3 -c "import cpdip"` anywhere.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${1:-build}
if [ ! -x .venv/bin/python ]; then
  /usr/bin/python3 -m venv --system-site-packages .venv
fi
CPDIP_CMAKE_BUILD_DIR="$PWD/$build_dir" .venv/bin/python -m pip install --quiet \
  --no-build-isolation --no-index --no-deps --disable-pip-version-check .
root=$PWD
version=$(cd / && "$root/.venv/bin/python" -c "import cpdip; print(cpdip.__version__)")
echo "python.sh: cpdip $version installed in .venv (source .venv/bin/activate, then import cpdip)"
# the Jupyter kernel "cpdip" (Python 3 (cpdip)) that runs this .venv's python,
# in the user's Jupyter folder (~/.local/share/jupyter/kernels/cpdip), so that
# examples/quickstart.ipynb, which names it, imports cpdip in Jupyter, VS Code
# or jupyter-nbconvert: Debian's own "python3" kernel runs /usr/bin/python3,
# outside the environment. When ipykernel is not installed (Debian's
# python3-ipykernel: scripts/test.sh installs it), the notebook has no kernel
# until it is and this runs again.
if .venv/bin/python -c "import ipykernel" 2>/dev/null; then
  .venv/bin/python -Xfrozen_modules=off -m ipykernel install --user --name cpdip \
    --display-name "Python 3 (cpdip)" \
    >/dev/null
  echo "python.sh: Jupyter kernel 'cpdip' runs $root/.venv/bin/python (examples/quickstart.ipynb uses it)"
else
  echo "python.sh: no Jupyter kernel registered: ipykernel is missing (apt-get install python3-ipykernel, then run this again)"
fi
