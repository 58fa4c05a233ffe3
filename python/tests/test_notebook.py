"""examples/quickstart.ipynb executed exactly as a user runs it after the
README's commands: `source .venv/bin/activate`, then Debian's
`jupyter-nbconvert --to notebook --execute`, with no PYTHONPATH (the build
tree is not on it) and from a folder outside the repository. The notebook
names the kernel "cpdip", which scripts/python.sh registers for .venv's
python: any error in a cell fails, and each figure cell must have drawn its
figure."""

import json
import os
import shutil
import subprocess

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
NOTEBOOK = os.path.join(REPO, "examples", "quickstart.ipynb")
VENV = os.path.join(REPO, ".venv")


def activated_environment():
    # what `source .venv/bin/activate` does to the environment, and nothing
    # the test run added: no PYTHONPATH, no build tree, no backend
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "MPLBACKEND", "PYTHONHOME", "CPDIP_CLI", "CPDIP_BUILD_DIR")}
    env["VIRTUAL_ENV"] = VENV
    env["PATH"] = os.path.join(VENV, "bin") + os.pathsep + env.get("PATH", "")
    return env


def test_the_quickstart_notebook_runs_from_the_environment(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    if shutil.which("jupyter-nbconvert") is None:
        pytest.skip("jupyter-nbconvert (Debian's jupyter-nbconvert) not installed")
    if not os.path.exists(os.path.join(VENV, "bin", "python")):
        pytest.skip(".venv not made: scripts/python.sh (the README's commands run it) makes it")
    env = activated_environment()
    # the kernel the notebook names is registered, and runs .venv's python
    # (as Debian's jupyter-nbconvert finds it: its own python's jupyter_client)
    nbconvert = shutil.which("jupyter-nbconvert", path=env["PATH"])
    with open(nbconvert) as f:
        jupyter_python = f.readline()[2:].strip().split()[0]
    specs = subprocess.run(
        [jupyter_python, "-c", "import json; from jupyter_client.kernelspec import "
         "KernelSpecManager; print(json.dumps(KernelSpecManager().get_all_specs()))"],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert specs.returncode == 0, specs.stderr
    kernel = json.loads(specs.stdout).get("cpdip")
    assert kernel, "no Jupyter kernel 'cpdip': scripts/python.sh registers it"
    # (one kernel name per user: the last checkout whose scripts/python.sh ran owns it)
    assert os.path.abspath(kernel["spec"]["argv"][0]) == os.path.join(VENV, "bin", "python"), (
        f"the Jupyter kernel 'cpdip' runs {kernel['spec']['argv'][0]}, another checkout's "
        f"environment: run scripts/python.sh in this one again")
    # the notebook names that kernel
    source = nbformat.read(NOTEBOOK, as_version=4)
    assert source.metadata.kernelspec.name == "cpdip"
    # as the user runs it: no kernel given, no PYTHONPATH, outside the repository
    out = subprocess.run(
        ["jupyter-nbconvert", "--to", "notebook", "--execute",
         "--ExecutePreprocessor.timeout=600", "--output-dir", str(tmp_path), NOTEBOOK],
        capture_output=True, text=True, env=env, timeout=900, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-4000:]
    nb = nbformat.read(tmp_path / "quickstart.ipynb", as_version=4)
    errors, figures = [], 0
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        for o in cell.outputs:
            if o.output_type == "error":
                errors.append(f"{o.ename}: {o.evalue}")
            if o.get("data", {}).get("image/png"):
                figures += 1
    assert not errors
    # the poles, Fig 6, the basin map and the swing fit
    assert figures == 4
    # the notebook in the repository is kept without outputs (a clean diff)
    assert all(not c.get("outputs") for c in source.cells if c.cell_type == "code")
