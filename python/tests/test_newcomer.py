"""What a newcomer meets in the first hour, each checked against an outside
fact: a raising progress callback reaches the caller as its own exception;
the environment ends a run by the simulator's verdict on the same states
(and on a state no longer finite); a property's array refuses an edit it
would lose; the discrete-time analysis takes a zero-order hold that SciPy
confirms; every argument is checked and named as Python calls it."""

import inspect
import math
import time

import numpy as np
import pytest

import cpdip
from conftest import run_json
from cpdip.env import CartPoleDouble, CartPoleDoubleVector

# ---------------------------------------------------------------- progress


def raise_zero(done, total):
    return 1 / 0


LONG_CALLS = {
    "batch": lambda p: cpdip.batch("fig6", th1=[0, 0.05], th2=[0], duration=0.5, progress=p),
    "montecarlo": lambda p: cpdip.montecarlo("fig6", samples=8, uncertainty={"cart.mass": 0.05},
                                             horizon=0.5, progress=p),
    "roa": lambda p: cpdip.roa("fig6", ray=[0, 0.1, 0, 0, 0, 0], horizon=0.5, progress=p),
}


@pytest.mark.parametrize("call", sorted(LONG_CALLS))
def test_a_raising_progress_callback_reaches_the_caller(call):
    # (before: std::terminate, "terminate called without an active exception")
    with pytest.raises(ZeroDivisionError):
        LONG_CALLS[call](raise_zero)
    # a callback of the wrong arity: Python's own TypeError
    with pytest.raises(TypeError, match="positional argument"):
        LONG_CALLS[call](lambda done: None)
    # the workers were stopped and joined: the same call runs again, whole
    seen = []
    LONG_CALLS[call](lambda done, total: seen.append(done))
    assert seen and seen[-1] >= 1


# ---------------------------------------------------------------- the environment's verdict


def simulator_fell_at_start(x0):
    # the simulator's verdict on x0 itself: a run of one period that falls at t = 0
    r = cpdip.simulate("fig6", x0=x0, duration=0.001)
    return r.fell and r.summary["fell_at_s"] == 0.0, r.summary["fell_reason"]


# states on either side of each limit (30 deg, the 0.5 m rail) and of the
# relative angle the environment used to read: th2 alone past 30 deg is no fall
LIMIT = math.radians(30.0)
STATES = {
    "upright": [0, 0, 0, 0, 0, 0],
    "th2 alone past 30 deg, th1 + th2 within": [0, 0.3, -0.6, 0, 0, 0],
    "th1 + th2 past 30 deg": [0, 0.3, 0.3, 0, 0, 0],
    "th1 past 30 deg": [0, LIMIT + 0.01, -LIMIT, 0, 0, 0],
    "off the rail": [0.51, 0, 0, 0, 0, 0],
    "on the rail": [0.49, 0, 0, 0, 0, 0],
}


@pytest.mark.parametrize("name", sorted(STATES))
def test_the_environment_judges_a_state_as_the_simulator_does(name):
    x0 = STATES[name]
    fell, reason = simulator_fell_at_start(x0)
    env = CartPoleDouble("fig6")
    env.reset(options={"x0": x0})
    # one period at 0 V moves a state by far less than its distance to a limit
    _, _, terminated, _, info = env.step(0.0)
    assert terminated == fell, (name, reason, info)
    if fell:
        assert info["fell_reason"] == reason


def test_the_issues_run_ends_in_the_environment_when_the_simulator_says():
    # x0 = [0, 0.05, -0.5, ...]: |th2| = 28.6 deg, |th1 + th2| = 25.8 deg: the
    # environment used to stop on |th2| alone (the relative angle). At 0 V
    # both integrate the same plant from it (the simulator's command is
    # -K (x_hat - x_ref) with K = 0), so both must end at the same period and
    # for the same reason
    x0 = [0, 0.05, -0.5, 0, 0, 0]
    sim = cpdip.simulate("fig6", x0=x0, gain=[0] * 6, duration=2.0)
    assert sim.fell, "the links fall from x0 at 0 V"
    env = CartPoleDouble("fig6")
    env.reset(options={"x0": x0})
    steps = 0
    while True:
        _, _, terminated, truncated, info = env.step(0.0)
        steps += 1
        if terminated or truncated:
            break
    # the simulator's verdict at sample k is the environment's after step k
    assert terminated and steps == round(sim.summary["fell_at_s"] / env.period), (
        steps, sim.summary["fell_at_s"], info.get("fell_reason"))
    assert info["fell_reason"] == sim.summary["fell_reason"]
    np.testing.assert_array_equal(info["state"], sim.final_state)
    # past step 28, where the relative angle passed 30 deg
    assert steps > 28


def test_a_state_no_longer_finite_ends_the_episode_without_nan():
    env = CartPoleDouble("fig6")
    env.reset(options={"x0": [0, 0.1, 0.1, 0, 1e9, 1e9]})
    obs, reward, terminated, truncated, info = env.step(10.0)
    assert terminated and not truncated
    assert info["fell_reason"] == "the state is no longer finite"
    assert np.all(np.isfinite(obs)) and np.isfinite(reward) and np.all(np.isfinite(info["state"]))
    with pytest.raises(cpdip.InputError, match="reset"):
        env.step(0.0)
    vec = CartPoleDoubleVector(2, "fig6")
    vec.reset(options={"x0": [0, 0.1, 0.1, 0, 1e9, 1e9]})
    obs, rewards, terminated, _, info = vec.step([0.0, 0.0])
    assert terminated.all() and np.all(np.isfinite(obs)) and np.all(np.isfinite(rewards))
    assert info["fell_reason"] == ["the state is no longer finite"] * 2


# ---------------------------------------------------------------- the environment's inputs


def test_the_environment_refuses_what_it_cannot_use():
    env = CartPoleDouble("fig6")
    env.reset(seed=1)
    for action in ([1.0, 2.0], [], "one", [np.nan]):
        with pytest.raises(cpdip.InputError, match="action"):
            env.step(action)
    env.step(np.array([0.5]))  # one command as an array of one
    env.step(0.5)              # or a number
    with pytest.raises(cpdip.InputError, match="num_envs"):
        CartPoleDoubleVector(2.7)
    with pytest.raises(cpdip.InputError, match="num_envs"):
        CartPoleDoubleVector(True)
    vec = CartPoleDoubleVector(2)
    with pytest.raises(cpdip.InputError, match=r"reset\(\)"):
        vec.step([0.0, 0.0])
    vec.reset(seed=0)
    with pytest.raises(cpdip.InputError, match="2 commands"):
        vec.step([0.0, 0.0, 0.0])
    vec.step([0.0, 0.0])


# ---------------------------------------------------------------- edits that would be lost


def test_a_propertys_array_refuses_an_element_edit():
    s = cpdip.Scenario("fig6")
    for edit in (lambda: s.gain.__setitem__((0, 1), -999.0), lambda: s.x0.__setitem__(1, 0.2),
                 lambda: s.x_ref.__setitem__(0, 1.0),
                 lambda: s.noise_variance.__setitem__(0, 1.0)):
        with pytest.raises(ValueError, match="read-only"):
            edit()
    # a whole array assigned sticks
    k = s.gain.copy()
    k[0, 1] = -150.0
    s.gain = k
    assert s.gain[0, 1] == -150.0
    x0 = s.x0.copy()
    x0[1] = 0.2
    s.x0 = x0
    assert s.x0[1] == 0.2


def test_a_held_rig_refuses_an_edit_and_says_how():
    m = cpdip.Model()
    with pytest.raises(cpdip.InputError, match=r"read-only; a model is built once"):
        m.rig.cart.mass = 3.0
    with pytest.raises(cpdip.InputError, match="read-only"):
        m.rig.gravity = 9.0
    with pytest.raises(cpdip.InputError, match="read-only"):
        m.rig.set("cart.mass", 3.0)
    s = cpdip.Scenario("fig6")
    with pytest.raises(cpdip.InputError, match=r"scenario.rig = r"):
        s.rig.cart.mass = 3.0
    # the way it says: a copy of one's own, assigned whole
    r = s.rig.copy()
    r.cart.mass = 3.0
    s.rig = r
    assert s.rig.cart.mass == 3.0
    assert cpdip.Model(r).rig.cart.mass == 3.0
    # a held rig still reads, compares and pickles as a rig
    import pickle
    assert isinstance(m.rig, cpdip.Rig) and m.rig == cpdip.Rig()
    back = pickle.loads(pickle.dumps(m.rig))
    back.cart.mass = 2.0  # unpickled: one's own
    assert back.cart.mass == 2.0


# ---------------------------------------------------------------- discrete-time analysis


def test_c2d_is_scipys_zero_order_hold():
    signal = pytest.importorskip("scipy.signal")
    A, B = cpdip.Model().linearize()
    Ad, Bd = cpdip.c2d(A, B, 1e-3)
    ref = signal.cont2discrete((A, B, np.eye(6), np.zeros((6, 1))), 1e-3, method="zoh")
    # two matrix exponentials of norm ~1: a few hundred ulps apart at most
    np.testing.assert_allclose(Ad, ref[0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(Bd, ref[1], rtol=0, atol=1e-13)


def test_margins_of_the_sampled_loop_take_c2d_and_speak_as_python_control():
    A, B = cpdip.Model().linearize()
    Q = np.diag([10, 100, 2500, 0, 0.1, 0.1])
    K, _ = cpdip.lqrd(A, B, Q, 0.01, 1e-3)
    Ad, Bd = cpdip.c2d(A, B, 1e-3)
    m = cpdip.margins(Ad, Bd, K, Ts=1e-3)
    assert m["closed_loop_stable"]
    # the closed loop's poles inside the unit circle, as the margins say
    assert np.all(np.abs(cpdip.poles(Ad, Bd, K, Ts=1e-3)) < 1)
    for key in ("gain_upper", "gain_lower"):
        assert m[key + "_db"] == pytest.approx(20 * math.log10(m[key]), rel=1e-12)
    # the same numbers as design()'s JSON of the same discrete design
    d = cpdip.design(discrete=True, Ts=1e-3)["margins"]
    for key in ("gain_upper", "gain_upper_db", "gain_lower", "gain_lower_db", "phase_deg"):
        assert m[key] == pytest.approx(d[key], rel=1e-9), key
    # an unbounded margin is inf, as python-control's: a double integrator
    # under state feedback has no phase crossover
    A2 = np.array([[0.0, 1.0], [0.0, 0.0]])
    B2 = np.array([[0.0], [1.0]])
    K2, _ = cpdip.lqr(A2, B2, np.eye(2), 1.0)
    m2 = cpdip.margins(A2, B2, K2)
    assert m2["gain_upper"] == math.inf and m2["gain_upper_db"] == math.inf
    assert m2["gain_lower"] == 0.0 and m2["gain_lower_db"] == -math.inf


def test_the_docstrings_say_where_discrete_systems_go_and_what_lqr_returns():
    for f in (cpdip.poles, cpdip.margins, cpdip.cost_matrix):
        assert "c2d" in f.__doc__, f.__name__
    assert "(K, S, E)" in cpdip.lqr.__doc__  # python-control's, beside ours


# ---------------------------------------------------------------- arguments


def test_identify_takes_units_for_an_array_as_for_a_file():
    swing = cpdip.synth_swing("elbow-locked", duration=6.0)
    th = swing["theta"]
    rad = cpdip.identify(th, period=swing["period"], experiment="elbow-locked")
    deg = cpdip.identify(np.degrees(th), period=swing["period"], experiment="elbow-locked",
                         units="deg")
    counts = cpdip.identify(th / (2 * np.pi) * 4096, period=swing["period"],
                            experiment="elbow-locked", units="counts", counts_per_rev=4096)
    # the same angles in other units: the same fit (the conversion rounds at 1 ulp)
    for fit in (deg, counts):
        np.testing.assert_allclose(fit["measured"], rad["measured"], rtol=0, atol=1e-12)
        assert fit["J"] == pytest.approx(rad["J"], rel=1e-6)
    with pytest.raises(cpdip.InputError, match="counts_per_rev"):
        cpdip.identify(th, period=swing["period"], experiment="elbow-locked", units="counts")


def test_a_misspelt_keyword_is_named_with_the_likely_one():
    with pytest.raises(TypeError, match=r"unknown keyword argument 'duraton' \(did you mean 'duration'\?\)"):
        cpdip.simulate("fig6", duraton=1.0)
    with pytest.raises(TypeError, match=r"'th3' \(did you mean 'th2'\?\)"):
        cpdip.batch(th3=[0.0])
    with pytest.raises(TypeError, match=r"Model\(\): unknown keyword argument 'rigg'"):
        cpdip.Model(rigg=None)


def test_a_wrong_type_is_named_not_cast():
    with pytest.raises(cpdip.InputError, match=r"grid = \(5.5, 5\): expected \(N, M\), whole numbers"):
        cpdip.roa(plane=("th1", "th2"), grid=(5.5, 5))
    with pytest.raises(cpdip.InputError, match="plane"):
        cpdip.roa(plane="th1")
    with pytest.raises(TypeError, match=r"roa\(\): points = 2.5: expected a whole number"):
        cpdip.roa(points=2.5)


def test_messages_speak_pythons_language():
    cases = [
        (lambda: cpdip.roa(ray=[0] * 6), "ray: expected a finite direction"),
        (lambda: cpdip.roa(plane=("th1", "th1")), "plane: expected two different"),
        (lambda: cpdip.roa(plane=("th1", "th2"), range=((1, 0), (0, 1))), "range 1:0"),
        (lambda: cpdip.montecarlo(samples=4, uncertainty={"cart.colour": 0.1}),
         "uncertainty cart.colour: not a numeric rig key"),
        (lambda: cpdip.montecarlo(samples=4, uncertainty={"cart.mass": -1}), "uncertainty"),
        (lambda: cpdip.montecarlo(samples=0, uncertainty={"cart.mass": 0.1}), "samples = 0"),
        (lambda: cpdip.tune(budget=0), "budget 0"),
    ]
    for call, expected in cases:
        with pytest.raises(cpdip.InputError) as e:
            call()
        assert expected in str(e.value)
        assert "--" not in str(e.value), str(e.value)
        assert "KEY=REL" not in str(e.value), str(e.value)


def test_roas_plane_comes_as_arrays():
    d = cpdip.roa("fig3", ideal=True, plane=("th1", "th2"), range=((-0.2, 0.2), (-0.1, 0.1)),
                  grid=(3, 2), horizon=1)["plane"]
    assert d["caught"].shape == (3, 2) and d["caught"].dtype == bool
    assert d["ran"].all() and d["fell_at_s"].shape == (3, 2)
    np.testing.assert_array_equal(d["th1"], [-0.2, 0.0, 0.2])
    np.testing.assert_array_equal(d["th2"], [-0.1, 0.1])
    assert d["boundary"].ndim == 2 and d["boundary"].shape[1] == 2
    # a run that did not fall is inf, one that fell is its time within the horizon
    assert np.all((d["fell_at_s"] == np.inf) | (d["fell_at_s"] <= 1.0 + 1e-9))
    # a caught run did not fall
    assert np.all(~d["caught"] | (d["fell_at_s"] == np.inf))
    # the same verdicts as the program's JSON lists of the same plane
    doc = run_json("roa", "--preset", "fig3", "--ideal", "--plane", "th1,th2", "--range=-0.2:0.2,-0.1:0.1",
                   "--grid", "3,2", "--horizon", "1")["plane"]
    np.testing.assert_array_equal(d["caught"], np.array(doc["caught"]).astype(bool))
    np.testing.assert_array_equal(d["th1"], doc["th1"])


def test_every_public_function_has_its_signature():
    for name in cpdip.__all__:
        obj = getattr(cpdip, name)
        if inspect.isfunction(obj) or inspect.isbuiltin(obj) or type(obj).__name__ == "builtin_function_or_method":
            sig = inspect.signature(obj)  # raised ValueError on every compiled function
            assert sig.parameters is not None, name
    assert list(inspect.signature(cpdip.simulate).parameters)[:2] == ["scenario", "params"]
    assert "angle_limit" in inspect.signature(CartPoleDouble).parameters
    assert list(inspect.signature(cpdip.Model().derivative).parameters) == ["x", "F"]


def test_every_docstring_with_angles_names_their_unit():
    for f in (cpdip.roa, cpdip.montecarlo, cpdip.tune):
        assert "DEGREES" in f.__doc__, f.__name__
    assert "RADIANS" in cpdip.batch.__doc__
    assert "radians" in CartPoleDouble.__doc__ and "radians" in CartPoleDoubleVector.__doc__
