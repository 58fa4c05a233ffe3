#!/usr/bin/python3
"""Independent Riccati solutions for cpdip's tests: SciPy (Debian python3-scipy).

Reads a JSON list of problems {"kind": "care"|"dare", "A", "B", "Q", "R"} and
writes the list of solutions P (row-major nested lists) as JSON.
"""
import json
import sys

import numpy as np
from scipy.linalg import solve_continuous_are, solve_discrete_are

problems = json.load(open(sys.argv[1]))
out = []
for p in problems:
    a, b, q, r = (np.array(p[k], dtype=float) for k in ("A", "B", "Q", "R"))
    solve = solve_continuous_are if p["kind"] == "care" else solve_discrete_are
    out.append(solve(a, b, q, r).tolist())
json.dump(out, open(sys.argv[2], "w"))
