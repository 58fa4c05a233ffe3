"""MATLAB's .mat files, loaded by a real outside reader (Octave, Debian's
octave-cli), checked against the CSV and the JSON of the same run: Octave
prints each variable with 17 significant digits (a double exactly), and the
CSV and JSON carry the same doubles exactly (17 digits; shortest
round-trip), so the comparisons are exact but for t, which trajectory.csv
prints with 6 decimals."""

import csv
import os
import shutil
import subprocess

import numpy as np
import pytest

from conftest import program, run_json

OCTAVE = shutil.which("octave-cli")
pytestmark = pytest.mark.skipif(OCTAVE is None, reason="octave-cli (Debian's octave) not installed")


def octave_load(path, names):
    """Each variable of a .mat file as Octave reads it: {name: (N, M) array},
    and for cellstrs the list of strings."""
    script = [f"s = load('{path}');"]
    for n in names:
        script.append(
            f"v = s.{n}; if iscell(v), printf('%s cell %d\\n', '{n}', numel(v)); "
            f"printf('%s\\n', v{{:}}); else, printf('%s %s %d %d\\n', '{n}', class(v), rows(v), "
            f"columns(v)); printf('%.17g\\n', v); end;")
    out = subprocess.run([OCTAVE, "--quiet", "--no-window-system", "--eval", " ".join(script)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    result, i = {}, 0
    while i < len(lines):
        head = lines[i].split()
        if head[1] == "cell":
            count = int(head[2])
            result[head[0]] = lines[i + 1:i + 1 + count]
            i += 1 + count
        else:
            name, cls, rows, cols = head[0], head[1], int(head[2]), int(head[3])
            assert cls == "double", (name, cls)
            values = np.array([float(v) for v in lines[i + 1:i + 1 + rows * cols]])
            # printf walks a matrix in MATLAB's column-major order
            result[name] = values.reshape((cols, rows)).T
            i += 1 + rows * cols
    return result


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


COLUMNS = ["t", "x", "th1", "th2", "xd", "th1d", "th2d", "u", "x_meas", "th1_meas", "th2_meas",
           "x_est", "th1_est", "th2_est", "xd_est", "th1d_est", "th2d_est"]


@pytest.mark.parametrize("preset", ["fig6", "fig8"])
def test_simulate_writes_trajectory_mat_equal_to_its_csv(preset, tmp_path):
    subprocess.run([program(), "simulate", "--preset", preset, "--duration", "2", "--out",
                    str(tmp_path)], check=True, capture_output=True, timeout=300)
    m = octave_load(tmp_path / "trajectory.mat", COLUMNS + ["state", "measured", "estimate", "columns"])
    header, rows = read_csv(tmp_path / "trajectory.csv")
    assert header == COLUMNS and m["columns"] == COLUMNS
    table = np.array([[float(v) for v in r] for r in rows])
    assert m["t"].shape == (len(rows), 1)
    np.testing.assert_allclose(m["t"][:, 0], table[:, 0], rtol=0, atol=5e-7)
    for j, name in enumerate(COLUMNS[1:], start=1):
        np.testing.assert_array_equal(m[name][:, 0], table[:, j], err_msg=name)
    np.testing.assert_array_equal(m["state"], table[:, 1:7])
    np.testing.assert_array_equal(m["measured"], table[:, 8:11])
    np.testing.assert_array_equal(m["estimate"], table[:, 11:17])


@pytest.mark.parametrize("args", [[], ["--discrete"], ["--model", "paper-circuit"]])
def test_lqr_mat_equals_its_json(args, tmp_path):
    path = tmp_path / "lqr.mat"
    doc = run_json("lqr", *args, "--mat", str(path))
    names = ["A", "B", "Q", "R", "K", "P", "K_mechanical"]
    m = octave_load(path, names)
    np.testing.assert_array_equal(m["K"][0], np.array(doc["K"]))
    np.testing.assert_array_equal(m["P"], np.array(doc["P"]))
    np.testing.assert_array_equal(m["Q"], np.array(doc["Q"]))
    np.testing.assert_array_equal(m["R"], np.array(doc["R"]))
    np.testing.assert_array_equal(m["K_mechanical"][0], np.array(doc["K_mechanical"]))
    assert m["A"].shape == (6, 6) and m["B"].shape == (6, 1)
    if not args:
        # the el model's A, B are `cpdip linearize`'s
        lin = run_json("linearize")
        np.testing.assert_array_equal(m["A"], np.array(lin["A"]))
        np.testing.assert_array_equal(m["B"][:, 0], np.array(lin["B"]))


def test_log_export_mat_equals_its_csv(tmp_path):
    log = tmp_path / "run.log"
    subprocess.run([program(), "run", "--preset", "fig6", "--duration", "0.5", "--log", str(log),
                    "--json"], check=True, capture_output=True, timeout=300)
    csv_path, mat_path = tmp_path / "run.csv", tmp_path / "run.mat"
    subprocess.run([program(), "log", "export", str(log), "--csv", str(csv_path), "--mat",
                    str(mat_path)], check=True, capture_output=True, timeout=300)
    header, rows = read_csv(csv_path)
    numeric = [h for h in header if h not in ("supervisor", "trip")]
    m = octave_load(mat_path, numeric + ["supervisor", "trip", "columns"])
    assert m["columns"] == numeric + ["supervisor", "trip"]
    col = {h: [r[i] for r in rows] for i, h in enumerate(header)}
    np.testing.assert_allclose(m["t"][:, 0], [float(v) for v in col["t"]], rtol=0, atol=5e-7)
    for name in numeric[1:]:
        want = np.array([float(v) for v in col[name]])
        if name in ("latency_us", "compute_us"):
            # the CSV prints these floats with 3 decimals
            np.testing.assert_allclose(m[name][:, 0], want, rtol=0, atol=5e-4, err_msg=name)
        else:
            np.testing.assert_array_equal(m[name][:, 0], want, err_msg=name)
    assert m["supervisor"] == col["supervisor"] and m["trip"] == col["trip"]


def test_log_export_needs_a_file_to_write(tmp_path):
    out = subprocess.run([program(), "log", "export", str(tmp_path / "x.log")],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "--csv" in out.stderr and "--mat" in out.stderr
