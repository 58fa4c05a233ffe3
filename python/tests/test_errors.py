"""Bad input raises cpdip.InputError (a ValueError) with the program's
message, and no input crashes the interpreter."""

import os
import subprocess
import sys

import numpy as np
import pytest

import cpdip
from conftest import run_fails

BAD_RIGS = {
    "out_of_range": "[cart]\nmass = -1\n",
    "not_toml": "name = \n",
    "unknown_key": open(os.path.join(os.path.dirname(__file__), "..", "..", "rigs", "paper.toml")).read()
    + "\n[cart2]\nmass = 1\n",
}


@pytest.mark.parametrize("name", sorted(BAD_RIGS))
def test_a_bad_rig_file_raises_the_programs_message(name, tmp_path):
    path = tmp_path / f"{name}.toml"
    path.write_text(BAD_RIGS[name])
    code, stderr = run_fails("params", "--check", str(path))
    assert code == 2
    with pytest.raises(cpdip.InputError) as e:
        cpdip.Rig.load(path)
    assert isinstance(e.value, ValueError)
    assert stderr == f"cpdip: {e.value}\n"


def test_a_bad_scenario_file_raises_the_programs_message(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('preset = "fig6"\n[run]\nduration = -1\n')
    code, stderr = run_fails("simulate", str(path))
    assert code == 2
    with pytest.raises(cpdip.InputError) as e:
        cpdip.simulate(str(path))
    assert stderr == f"cpdip: {e.value}\n"


def test_a_missing_file_names_it(tmp_path):
    with pytest.raises(cpdip.InputError, match="nowhere.toml"):
        cpdip.Rig.load(tmp_path / "nowhere.toml")
    with pytest.raises(cpdip.InputError, match="nowhere.toml"):
        cpdip.simulate(str(tmp_path / "nowhere.toml"))


def test_an_unknown_equilibrium_says_what_is_expected():
    code, stderr = run_fails("linearize", "--equilibrium", "sideways")
    with pytest.raises(cpdip.InputError) as e:
        cpdip.Model().linearize("sideways")
    assert stderr == f"cpdip: {e.value}\n"


def test_a_rig_key_is_checked_as_in_a_file():
    rig = cpdip.Rig()
    with pytest.raises(cpdip.InputError, match=r"cart.mass = -1: expected a finite number > 0"):
        rig.cart.mass = -1
    assert rig.cart.mass == cpdip.Rig().cart.mass  # unchanged
    with pytest.raises(cpdip.InputError, match="link1.com"):
        rig.link1.com = 2 * rig.link1.length
    with pytest.raises(cpdip.InputError, match="expected a number"):
        rig.cart.mass = "heavy"
    with pytest.raises(cpdip.InputError, match="friction_model"):
        rig.friction_model = "sticky"
    with pytest.raises(AttributeError):
        rig.cart.colour = 1
    with pytest.raises(AttributeError):
        _ = rig.wheels
    with pytest.raises(cpdip.InputError, match="unknown"):
        rig.get("cart.colour")


@pytest.mark.parametrize("x,F,match", [
    ([0, 0, 0], 0.0, "expected 6 numbers"),
    ([0, np.nan, 0, 0, 0, 0], 0.0, "finite"),
    (np.zeros((3, 5)), 0.0, r"\(N, 6\)"),
    (np.zeros((3, 6)), np.zeros(4), "3 forces"),
    (np.zeros((3, 6)), np.inf, "finite"),
    ([[np.inf] * 6], [0.0], "finite"),
    ("abc", 0.0, "expected numbers"),
    (np.zeros((2, 2, 6)), 0.0, "dimensions"),
])
def test_bad_states_and_forces(x, F, match):
    with pytest.raises(cpdip.InputError, match=match):
        cpdip.Model().derivative(x, F)


@pytest.mark.parametrize("call,match", [
    (lambda: cpdip.lqr(np.zeros((6, 5)), np.zeros((6, 1)), np.eye(6), 1), "square"),
    (lambda: cpdip.lqr(np.zeros((6, 6)), np.zeros((5, 1)), np.eye(6), 1), "B: expected 6 x n"),
    (lambda: cpdip.lqr(np.eye(6), np.ones((6, 1)), np.eye(5), 1), "Q: expected 6 x 6"),
    (lambda: cpdip.lqr(*cpdip.Model().linearize(), np.eye(6), [[np.nan]]), "finite"),
    (lambda: cpdip.lqr(*cpdip.Model().linearize(), np.eye(6), -1.0), "R"),
    (lambda: cpdip.lqrd(*cpdip.Model().linearize(), np.eye(6), 1.0, 0.0), "sample period"),
    (lambda: cpdip.bryson([0.1] * 5 + [-1.0], 10.0), ""),
    (lambda: cpdip.design(model="spice"), "model"),
    (lambda: cpdip.design(r=0.0), "r = 0"),
    (lambda: cpdip.simulate("fig99"), "not a preset"),
    (lambda: cpdip.simulate("fig6", duration=-1), "duration -1"),
    (lambda: cpdip.simulate("fig6", gain=[1, 2, 3]), "gain"),
    (lambda: cpdip.simulate("fig6", x0=[0, 0, 0, 0, 0, np.inf]), "x0"),
    (lambda: cpdip.simulate("fig6", seed=-3), "seed"),
    (lambda: cpdip.batch("fig6", threads=-1), "threads"),
    (lambda: cpdip.batch("fig6", th1=[]), "th1"),
    (lambda: cpdip.Model().circuit("quantum"), ""),
    (lambda: cpdip.Model().circuit().netlist(t_stop=-1), "t_stop"),
    (lambda: cpdip.Model().bm_derivative([0, 2.0, 0, 0, 0, 0], 0.0), ""),
    (lambda: cpdip.Model().step([0] * 6, 0.0, 0.0), "h = 0"),
    (lambda: cpdip.Scenario("fig99"), "preset"),
    (lambda: cpdip.Model("/nonexistent/rig.toml"), "rig.toml"),
])
def test_bad_arguments_raise_input_error(call, match):
    with pytest.raises(cpdip.InputError, match=match):
        call()


def test_no_input_crashes_the_interpreter():
    # a child interpreter throws many bad values at every entry point: it
    # must end normally (exit 0), whatever each call raised
    code = r'''
import itertools, numpy as np, cpdip
values = [None, 0, -1, 1e308, float("nan"), float("inf"), "x", "", [], [1] * 7, np.zeros((0, 6)),
          np.zeros((2, 6)), np.zeros(6), np.full(6, np.nan), object(), {"a": 1}, b"\x00"]
m = cpdip.Model()
calls = [m.derivative, m.bm_derivative, m.linearize, m.energy, m.kinetic_energy, m.to_bm,
         m.mixed_potential, m.circuit, m.mass_matrix, cpdip.Rig.load, cpdip.Rig.parse,
         cpdip.simulate, cpdip.bryson, cpdip.Scenario, cpdip.Model,
         lambda a: cpdip.lqr(a, a, a, a), lambda a: cpdip.poles(a, a, a),
         lambda a: cpdip.margins(a, a, a), lambda a: cpdip.controllability(a, a),
         lambda a: cpdip.simulate("fig6", gain=a), lambda a: cpdip.simulate("fig6", x0=a),
         lambda a: cpdip.simulate("fig6", duration=a, record=False),
         lambda a: cpdip.Rig().set("cart.mass", a), lambda a: cpdip.Rig().set("name", a),
         lambda a: setattr(cpdip.Rig().encoders, "quadrature", a),
         lambda a: m.circuit().netlist(x0=a), lambda a: m.step(a, a, a)]
outcomes = set()
for f, v in itertools.product(calls, values):
    try:
        f(v)
        outcomes.add("ok")
    except (ValueError, TypeError, AttributeError, ArithmeticError) as e:
        outcomes.add(type(e).__name__)
print(sorted(outcomes))
'''
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "InputError" in out.stdout
