"""The module's numbers against independent sources: central differences of
its own derivative, SciPy's Riccati solvers, the Brayton-Moser form against
the Euler-Lagrange one, and energy conservation on a frictionless rig."""

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import approx_fprime

import cpdip

EQUILIBRIA = ["upright", "down", "up-down", "down-up"]


def central_jacobian(f, x, h):
    cols = []
    for i in range(len(x)):
        e = np.zeros(len(x))
        e[i] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize("eq", EQUILIBRIA)
def test_linearize_is_the_central_difference_of_derivative(eq):
    model = cpdip.Model()
    A, B = model.linearize(eq)
    x_eq = cpdip.Model.equilibrium_state(eq)
    # central differences: truncation h^2/6 |f'''| (f's third derivatives are
    # O(100) on this rig: 1e-10) plus rounding eps |f| / h (|f| ~ 10: 2e-10 at
    # h = 1e-6); 1e-7 absolute on entries of magnitude up to ~100 leaves room
    h = 1e-6
    Ad = central_jacobian(lambda x: model.derivative(x, 0.0), x_eq, h)
    Bd = (model.derivative(x_eq, h) - model.derivative(x_eq, -h)) / (2 * h)
    np.testing.assert_allclose(A, Ad, rtol=0, atol=1e-7)
    np.testing.assert_allclose(B[:, 0], Bd, rtol=0, atol=1e-7)


def test_linearize_against_scipys_approx_fprime():
    model = cpdip.Model()
    A, _ = model.linearize("upright")
    x_eq = np.zeros(6)
    # approx_fprime's forward differences: error ~ h/2 |f''| + eps |f| / h,
    # about 1e-6 at its sqrt(eps) step: 1e-5 absolute
    for row in range(6):
        g = approx_fprime(x_eq, lambda x: model.derivative(x, 0.0)[row], 1.49e-8)
        np.testing.assert_allclose(A[row], g, rtol=0, atol=1e-5)


def test_vectorised_derivative_equals_one_state_at_a_time():
    model = cpdip.Model()
    rng = np.random.default_rng(7)
    x = rng.uniform(-3, 3, size=(200, 6))
    f = rng.uniform(-10, 10, size=200)
    many = model.derivative(x, f)
    assert many.shape == (200, 6)
    for i in range(200):
        np.testing.assert_array_equal(many[i], model.derivative(x[i], f[i]))
    # one force for all states
    np.testing.assert_array_equal(model.derivative(x, 2.0)[5], model.derivative(x[5], 2.0))


def paper_weights():
    return np.diag([10.0, 100.0, 2500.0, 0.0, 0.1, 0.1]), np.array([[0.01]])


@pytest.mark.parametrize("rig", [None, "identified"])
def test_lqr_against_scipys_care(rig, request):
    import os
    path = None if rig is None else os.path.join(
        os.path.dirname(__file__), "..", "..", "rigs", "identified.toml")
    A, B = cpdip.Model(path).linearize()
    Q, R = paper_weights()
    K, P = cpdip.lqr(A, B, Q, R)
    P_ref = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K_ref = np.linalg.solve(R, B.T @ P_ref)
    # two backward-stable Schur solvers on the same data: they agree to the
    # CARE's conditioning times eps; P's entries span 1e-2..1e4 and K's
    # magnitude is ~1e3, so 1e-7 relative is many times the rounding
    np.testing.assert_allclose(P, P_ref, rtol=1e-7, atol=1e-9 * np.abs(P_ref).max())
    np.testing.assert_allclose(K, K_ref, rtol=1e-7)
    # the closed loop is stable and its poles are eig(A - B K)
    assert (np.real(cpdip.poles(A, B, K)) < 0).all()


def test_dlqr_and_lqrd_against_scipys_dare():
    A, B = cpdip.Model().linearize()
    Q, R = paper_weights()
    Ts = 1e-3
    Ad = scipy.linalg.expm(A * Ts)
    # the ZOH input matrix: the top-right block of expm([[A, B], [0, 0]] Ts)
    M = np.zeros((7, 7))
    M[:6, :6] = A
    M[:6, 6:] = B
    Bd = scipy.linalg.expm(M * Ts)[:6, 6:]
    K, P = cpdip.dlqr(Ad, Bd, Q, R)
    P_ref = scipy.linalg.solve_discrete_are(Ad, Bd, Q, R)
    K_ref = np.linalg.solve(R + Bd.T @ P_ref @ Bd, Bd.T @ P_ref @ Ad)
    # the DARE at Ts = 1 ms is worse conditioned than the CARE (P ~ 1e6 with
    # Q ~ 1e3): 1e-6 relative
    np.testing.assert_allclose(P, P_ref, rtol=1e-6, atol=1e-9 * np.abs(P_ref).max())
    np.testing.assert_allclose(K, K_ref, rtol=1e-6)
    K2, P2 = cpdip.lqrd(A, B, Q, R, Ts)
    np.testing.assert_allclose(K2, K_ref, rtol=1e-6)
    assert (np.abs(cpdip.poles(Ad, Bd, K2, Ts)) < 1).all()


def test_bryson_is_its_closed_form():
    Q, R = cpdip.bryson([0.1, 0.05, 0.02, np.inf, 1.0, 1.0], 10.0)
    # 1/e^2 in floating point: within a rounding or two of the exact values
    np.testing.assert_allclose(np.diag(Q), [100.0, 400.0, 2500.0, 0.0, 1.0, 1.0], rtol=1e-15)
    assert np.count_nonzero(Q - np.diag(np.diag(Q))) == 0
    assert abs(R[0, 0] - 0.01) <= 1e-17


def test_lqr_margins_hold_the_return_difference():
    A, B = cpdip.Model().linearize()
    Q, R = paper_weights()
    K, _ = cpdip.lqr(A, B, Q, R)
    m = cpdip.margins(A, B, K)
    # Kalman's inequality |1 + L(jw)| >= 1 for any LQR: a phase margin of at
    # least 60 deg and an upper gain margin of infinity (the grid's rounding),
    # inf as python-control gives it
    assert m["closed_loop_stable"]
    assert m["min_return_difference"] >= 1 - 1e-9
    assert m["phase_deg"] >= 60 - 1e-6
    assert m["gain_upper"] == float("inf") and m["gain_upper_db"] == float("inf")


def test_brayton_moser_gives_the_same_motion():
    rig = cpdip.Rig()
    model = cpdip.Model(rig)
    rng = np.random.default_rng(3)
    x = rng.uniform(-1.0, 1.0, size=(100, 6))
    x[:, 0] = 0.0  # the virtual capacitor's -x/C1 vanishes at x = 0
    x[:, 1:3] *= 0.6  # inside the BM coordinates' domain (|th1|, |th1 + th2| < pi/2)
    el = model.derivative(x, 1.0)
    bm = model.bm_derivative(x, 1.0)
    # two formulations, both solving a 3x3 system: rounding ~1e-12 on
    # accelerations of order 10-100
    np.testing.assert_allclose(bm, el, rtol=0, atol=1e-9)


def test_energy_is_conserved_without_friction():
    rig = cpdip.Rig()
    rig.cart.friction = 0.0
    rig.link1.friction = 0.0
    rig.link2.friction = 0.0
    model = cpdip.Model(rig)
    assert model.dissipated_power([0, 3.0, -0.3, 0.1, 0.3, -5.0]) == 0.0

    def drift(h):
        # a swing from near hanging (th1 = pi - 0.4), 1 s at step h, F = 0
        x = np.array([0.0, np.pi - 0.4, 0.3, 0.0, 0.0, 0.0])
        e0 = model.energy(x)
        for _ in range(round(1.0 / h)):
            x = model.step(x, 0.0, h)
        return abs(model.energy(x) - e0)

    d1, d2 = drift(1e-3), drift(5e-4)
    # without friction T + V is conserved; RK4's error is O(h^4): about
    # 6e-11 J at 1 ms on this swing (of ~0.7 J), and halving h divides it
    # by ~16; a wrong force or a friction left in gives mJ, and no order
    assert d1 < 1e-9
    assert d2 < d1 / 8


def test_the_circuits_netlist_runs_through_the_same_numbers():
    c = cpdip.Model().circuit("exact")
    A, _ = cpdip.Model().linearize()
    S = c.to_mechanical
    # the circuit's state space is the mechanics' in the circuit's coordinates
    np.testing.assert_allclose(S @ c.A @ np.linalg.inv(S), A, rtol=0, atol=1e-9 * np.abs(A).max())
    text = c.netlist(x0=[0, 0.05, -0.05, 0, 0, 0], t_stop=0.1)
    assert "tran 0.001 0.1" in text and text.rstrip().endswith(".end")
