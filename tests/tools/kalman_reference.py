#!/usr/bin/python3
"""Independent steady-state Kalman filters for cpdip's tests.

Reads a JSON list of problems {"Ad", "C", "W", "V"} and writes, for each,
{"P": the a-priori error covariance, "L": the measurement update's gain}
from SciPy's solve_discrete_are on the dual problem (Debian python3-scipy),
and, when Octave's control package is there (Debian octave-control), the
same from its dlqe as {"octave": {"P", "L"}}.
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
from scipy.linalg import solve_discrete_are

problems = json.load(open(sys.argv[1]))
out = []
for p in problems:
    ad, c, w, v = (np.array(p[k], dtype=float) for k in ("Ad", "C", "W", "V"))
    P = solve_discrete_are(ad.T, c.T, w, v)
    L = P @ c.T @ np.linalg.inv(c @ P @ c.T + v)
    out.append({"P": P.tolist(), "L": L.tolist()})

# Octave's dlqe(A, G, C, Q, R): M the measurement update's gain, P the a-priori covariance
with tempfile.TemporaryDirectory() as d:
    script = ["pkg load control;", "format long;"]
    for i, p in enumerate(problems):
        for k in ("Ad", "C", "W", "V"):
            rows = ";".join(" ".join(repr(float(x)) for x in r) for r in p[k])
            script.append(f"{k}{i} = [{rows}];")
        script.append(f"[M, P] = dlqe(Ad{i}, eye(rows(Ad{i})), C{i}, W{i}, V{i});")
        script.append(f"dlmwrite('{d}/M{i}.txt', M, 'precision', '%.17g');")
        script.append(f"dlmwrite('{d}/P{i}.txt', P, 'precision', '%.17g');")
    path = os.path.join(d, "run.m")
    open(path, "w").write("\n".join(script) + "\n")
    r = subprocess.run(["octave-cli", "--no-gui", "--quiet", path], capture_output=True, text=True)
    if r.returncode == 0:
        for i in range(len(problems)):
            M = np.loadtxt(f"{d}/M{i}.txt", delimiter=",", ndmin=2)
            Po = np.loadtxt(f"{d}/P{i}.txt", delimiter=",", ndmin=2)
            out[i]["octave"] = {"P": Po.tolist(), "L": M.tolist()}
    else:
        sys.stderr.write("octave's dlqe not run: " + r.stderr[-400:] + "\n")
json.dump(out, open(sys.argv[2], "w"))
