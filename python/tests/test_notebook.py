"""examples/quickstart.ipynb executed as a user would (Debian's
jupyter-nbconvert and python3-ipykernel): any error in a cell fails, and each
figure cell must have drawn its figure."""

import os
import shutil
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
NOTEBOOK = os.path.join(REPO, "examples", "quickstart.ipynb")


def test_the_quickstart_notebook_runs(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    if shutil.which("jupyter-nbconvert") is None:
        pytest.skip("jupyter-nbconvert (Debian's jupyter-nbconvert) not installed")
    env = dict(os.environ)
    env.pop("MPLBACKEND", None)  # the kernel's inline backend draws into the notebook
    out = subprocess.run(
        ["jupyter-nbconvert", "--to", "notebook", "--execute",
         "--ExecutePreprocessor.timeout=600", "--ExecutePreprocessor.kernel_name=python3",
         "--output-dir", str(tmp_path), NOTEBOOK],
        capture_output=True, text=True, env=env, timeout=900, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-4000:]
    nb = nbformat.read(tmp_path / "quickstart.ipynb", as_version=4)
    errors, figures = [], 0
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        for o in cell.outputs:
            if o.output_type == "error":
                errors.append(o.ename)
            if o.get("data", {}).get("image/png"):
                figures += 1
    assert not errors
    # the poles, Fig 6, the basin map and the swing fit
    assert figures == 4
    # the notebook in the repository is kept without outputs (a clean diff)
    source = nbformat.read(NOTEBOOK, as_version=4)
    assert all(not c.get("outputs") for c in source.cells if c.cell_type == "code")
