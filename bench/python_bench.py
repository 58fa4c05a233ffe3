#!/usr/bin/env python3
"""The Python module's speed, as ratios against baselines measured in the
same run (docs/python.md): a benchmark script, not a test.

  derivative   cpdip.Model.derivative on 10^6 states against the same model
               vectorised in numpy (whole-array operations, the mass matrix
               inverted in closed form): target at most 0.05x
  batch        cpdip.batch of 1024 runs (32 x 32 initial angles, fig6, 10 s)
               against `cpdip batch` of the same grid (process start, JSON and
               all): target at most 1.1x
  env          the vectorised environment's steps per second (N rigs in
               lockstep) beside the single one's

  PYTHONPATH=build/python python3 bench/python_bench.py [--program build/apps/cpdip/cpdip] [--repeat 3]
  (or with the .venv of scripts/python.sh active)
Prints each median and ratio; --json for a machine-readable line."""

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

import cpdip
from cpdip.env import CartPoleDouble, CartPoleDoubleVector


def median_time(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def numpy_derivative(rig, D, x, F):
    """The Euler-Lagrange model (eqs 1-8, docs/brayton-moser.md) vectorised
    in numpy as a numpy user would write it at its fastest: M(q) qdd = r with
    M's 3x3 inverse in closed form (its adjugate over its determinant, as the
    library does), whole-array operations only (no per-state Python, no
    batched LAPACK solve, which is 3x slower here)."""
    m0, m1, m2 = rig.cart.mass, rig.link1.mass, rig.link2.mass
    l1, l2, L1 = rig.link1.com, rig.link2.com, rig.link1.length
    I1, I2, g = rig.link1.inertia, rig.link2.inertia, rig.gravity
    m = m0 + m1 + m2
    a, b, c = m1 * l1 + m2 * L1, m2 * l2, m2 * L1 * l2
    j12 = m1 * l1 * l1 + I1 + m2 * (L1 * L1 + l2 * l2) + I2
    j2 = m2 * l2 * l2 + I2
    th1, th2 = x[:, 1], x[:, 2]
    w0, w1, w2 = x[:, 3], x[:, 4], x[:, 5]
    s1, c1, s2, c2 = np.sin(th1), np.cos(th1), np.sin(th2), np.cos(th2)
    s12 = s1 * c2 + c1 * s2
    c12 = c1 * c2 - s1 * s2
    w12 = w1 + w2
    m02 = -b * c12
    m01 = m02 - a * c1
    m11 = j12 + 2 * c * c2
    m12 = j2 + c * c2
    r0 = F - D[0, 0] * w0 - (a * s1 * w1 * w1 + b * s12 * w12 * w12)
    r1 = -(D[1, 1] * w1 + D[1, 2] * w2) + c * s2 * w2 * (2 * w1 + w2) + g * a * s1 + g * b * s12
    r2 = -(D[2, 1] * w1 + D[2, 2] * w2) - c * s2 * w1 * w1 + g * b * s12
    a00 = m11 * j2 - m12 * m12
    a01 = m02 * m12 - m01 * j2
    a02 = m01 * m12 - m02 * m11
    a11 = m * j2 - m02 * m02
    a12 = m01 * m02 - m * m12
    a22 = m * m11 - m01 * m01
    inv = 1.0 / (m * a00 + m01 * a01 + m02 * a02)
    out = np.empty_like(x)
    out[:, 0], out[:, 1], out[:, 2] = w0, w1, w2
    out[:, 3] = (a00 * r0 + a01 * r1 + a02 * r2) * inv
    out[:, 4] = (a01 * r0 + a11 * r1 + a12 * r2) * inv
    out[:, 5] = (a02 * r0 + a12 * r1 + a22 * r2) * inv
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--program", default=os.path.join(os.path.dirname(__file__), "..", "build", "apps", "cpdip", "cpdip"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--states", type=int, default=1_000_000)
    ap.add_argument("--json", action="store_true")
    o = ap.parse_args()
    out = {}

    # derivative on 10^6 states
    rig = cpdip.Rig()
    model = cpdip.Model(rig)
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, size=(o.states, 6))
    F = rng.uniform(-10, 10, size=o.states)
    D = model.damping_matrix
    ref = numpy_derivative(rig, D, x, F)
    got = model.derivative(x, F)
    # the baseline computes the same model (libm's sin and cos against
    # SLEEF's, both within 1 ulp): the same numbers to rounding
    assert np.allclose(got, ref, rtol=1e-9, atol=1e-9), np.abs(got - ref).max()
    t_np = median_time(lambda: numpy_derivative(rig, D, x, F), o.repeat)
    t_cp = median_time(lambda: model.derivative(x, F), o.repeat)
    out["derivative"] = {"states": o.states, "cpdip_s": t_cp, "numpy_s": t_np, "ratio": t_cp / t_np,
                         "target": 0.05}

    # batch of 1024
    th = np.linspace(-0.2, 0.2, 32)
    t_py = median_time(lambda: cpdip.batch("fig6", th1=th, th2=th, duration=10), o.repeat)
    cmd = [o.program, "batch", "--preset", "fig6", "--th1", "-0.2:0.2:32", "--th2", "-0.2:0.2:32",
           "--duration", "10", "--json"]
    t_cli = median_time(lambda: subprocess.run(cmd, check=True, capture_output=True), o.repeat)
    out["batch"] = {"runs": 1024, "python_s": t_py, "program_s": t_cli, "ratio": t_py / t_cli, "target": 1.1}

    # the environments
    single = CartPoleDouble()
    single.reset(seed=0)
    steps = 20000

    def run_single():
        for _ in range(steps):
            single.step([0.0])
            if single._done:
                single.reset(seed=0)

    t_single = median_time(run_single, o.repeat)
    n = 256
    vec = CartPoleDoubleVector(n)
    vec.reset(seed=0)
    zeros = np.zeros(n)
    vsteps = 2000
    t_vec = median_time(lambda: [vec.step(zeros) for _ in range(vsteps)], o.repeat)
    out["env"] = {"single_steps_per_s": steps / t_single, "vector_envs": n,
                  "vector_steps_per_s": n * vsteps / t_vec,
                  "ratio": (n * vsteps / t_vec) / (steps / t_single)}

    if o.json:
        print(json.dumps(out))
        return
    d, b, e = out["derivative"], out["batch"], out["env"]
    print(f"derivative, {d['states']} states: cpdip {d['cpdip_s'] * 1e3:.1f} ms, numpy {d['numpy_s'] * 1e3:.1f} ms: "
          f"{d['ratio']:.3f}x (target <= {d['target']}x)")
    print(f"batch of 1024: Python {b['python_s']:.2f} s, the program {b['program_s']:.2f} s: "
          f"{b['ratio']:.2f}x (target <= {b['target']}x)")
    print(f"environment: single {e['single_steps_per_s']:.0f} steps/s, {e['vector_envs']} in lockstep "
          f"{e['vector_steps_per_s']:.0f} steps/s: {e['ratio']:.1f}x")


if __name__ == "__main__":
    sys.exit(main())
