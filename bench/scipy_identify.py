#!/usr/bin/python3
"""The baseline of BM_IdentifySwing: the same eq-24 fit done the SciPy way.

Nelder-Mead (scipy.optimize.minimize) over (w_n, b/J, theta0, omega0, offset),
as cpdip fits, from the same first guess, each evaluation an adaptive RK45 solve_ivp of eq 24 over the
record (rtol 1e-8, atol 1e-10, t_eval at the samples), squared angle error.

usage: scipy_identify.py RECORD.csv MASS COM G WN BETA THETA0 OMEGA0
prints JSON {"seconds", "evaluations", "J", "b"}: the fit's wall time alone.
"""
import json
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

path = sys.argv[1]
mass, com, g, wn0, beta0, th0, om0 = (float(v) for v in sys.argv[2:9])
data = np.loadtxt(path, delimiter=",", skiprows=1)
t, theta = data[:, 0], data[:, 1]


def sse(p):
    wn, beta, a, w, offset = p
    if wn <= 0.0 or beta < 0.0:
        return 1e300
    k = wn * wn
    sol = solve_ivp(lambda _t, y: [y[1], -k * np.sin(y[0]) - beta * y[1]], (t[0], t[-1]),
                    [a, w], method="RK45", t_eval=t, rtol=1e-8, atol=1e-10)
    if not sol.success:
        return 1e300
    e = theta - sol.y[0] - offset
    return float(e @ e)


start = time.perf_counter()
res = minimize(sse, [wn0, beta0, th0, om0, 0.0], method="Nelder-Mead",
               options={"xatol": 1e-9, "fatol": 1e-12, "maxiter": 20000, "maxfev": 20000})
seconds = time.perf_counter() - start
wn, beta = res.x[0], res.x[1]
J = mass * g * com / (wn * wn)
print(json.dumps({"seconds": seconds, "evaluations": int(res.nfev), "J": J, "b": beta * J}))
