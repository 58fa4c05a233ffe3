"""cpdip.env: the same seed gives the same episode, the shapes and bounds
are the documented ones, an episode terminates on a fall and is truncated at
its horizon, and the vectorised form (SIMD lanes) equals N single ones bit
for bit."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import cpdip
from cpdip.env import CartPoleDouble, CartPoleDoubleVector

# the paper's LQR on the built-in rig: balances from the reset's small angles
A, B = cpdip.Model().linearize()
K, _ = cpdip.lqr(A, B, np.diag([10, 100, 2500, 0, 0.1, 0.1]), 0.01)
K = K[0]


def episode(env, seed, steps, policy=lambda o: -K @ o):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, r, te, tr, _ = env.step([policy(obs)])
        out.append(obs)
        if te or tr:
            break
    return np.array(out)


@pytest.mark.parametrize("signal_chain", [False, True])
def test_the_same_seed_gives_the_same_episode(signal_chain):
    env = CartPoleDouble("fig7", signal_chain=signal_chain)
    a = episode(env, 7, 300)
    b = episode(env, 7, 300)
    c = episode(CartPoleDouble("fig7", signal_chain=signal_chain), 7, 300)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)
    d = episode(env, 8, 300)
    assert not np.array_equal(a, d)


def test_the_signal_chain_observes_the_estimate_not_the_state():
    env = CartPoleDouble("fig7", signal_chain=True)
    obs, info = env.reset(seed=3)
    for _ in range(50):
        obs, _, _, _, info = env.step([-K @ obs])
    # the encoders' quantisation and Fig 7's noise: near the state, not it
    assert not np.array_equal(obs, info["state"])
    assert np.abs(obs[:3] - info["state"][:3]).max() < 0.01


def test_shapes_and_bounds():
    env = CartPoleDouble()
    obs, info = env.reset(seed=0)
    assert obs.shape == (6,) and obs.dtype == np.float64
    assert env.observation_space.shape == (6,) and env.action_space.shape == (1,)
    assert env.action_space.low[0] == -10.0 and env.action_space.high[0] == 10.0
    assert env.observation_space.contains(obs)
    assert np.abs(obs[1:3]).max() <= 0.05 and obs[0] == 0.0
    obs, r, te, tr, info = env.step(env.action_space.sample())
    assert obs.shape == (6,) and isinstance(r, float) and r <= 0.0
    assert te is False and tr is False
    # the reward is minus the paper's stage cost of the true state and the
    # command held: (x'Qx + R u^2) Ts
    x, u = info["state"], info["u"]
    q = np.array([10, 100, 2500, 0, 0.1, 0.1])
    assert r == pytest.approx(-(x @ (q * x) + 0.01 * u * u) * 1e-3, rel=1e-12)
    # a command beyond the drive's limit is clipped to it
    _, _, _, _, info = env.step([1e3])
    assert info["u"] == 10.0


def test_terminated_on_a_fall():
    env = CartPoleDouble()
    obs, _ = env.reset(seed=0, options={"x0": [0, 0.3, 0, 0, 0, 0]})
    for k in range(5000):
        obs, r, te, tr, info = env.step([0.0])
        if te or tr:
            break
    assert te and not tr
    x = info["state"]
    assert max(abs(x[1]), abs(x[2])) > np.radians(30) or abs(x[0]) > env.rail
    with pytest.raises(cpdip.InputError, match="reset"):
        env.step([0.0])


def test_truncated_at_the_horizon():
    env = CartPoleDouble(horizon=0.5)
    obs, _ = env.reset(seed=1)
    steps = 0
    while True:
        obs, r, te, tr, _ = env.step([-K @ obs])
        steps += 1
        if te or tr:
            break
    assert tr and not te and steps == 500


@pytest.mark.parametrize("n", [1, 5, 16, 37])
def test_the_vectorised_form_equals_n_single_ones(n):
    vec = CartPoleDoubleVector(n, "fig6")
    rng = np.random.default_rng(5)
    obs, _ = vec.reset(seed=100)
    singles = [CartPoleDouble("fig6") for _ in range(n)]
    single_obs = [s.reset(seed=100 + i)[0] for i, s in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.array(single_obs))
    for _ in range(400):
        # the LQR plus a random push: different commands in every lane
        u = -obs @ K + rng.uniform(-2, 2, size=n)
        obs, rew, te, tr, info = vec.step(u)
        for i, s in enumerate(singles):
            o, r, t1, t2, _ = s.step([u[i]])
            assert not (t1 or t2)
            np.testing.assert_array_equal(obs[i], o)
            assert rew[i] == r
        assert not te.any() and not tr.any()


def test_the_vectorised_form_resets_what_ends():
    vec = CartPoleDoubleVector(3, horizon=0.01)
    vec.reset(seed=0)
    for _ in range(9):
        obs, _, te, tr, info = vec.step(np.zeros(3))
        assert not tr.any()
    obs, _, te, tr, info = vec.step(np.zeros(3))
    assert tr.all() and info["_final_observation"].all()
    assert obs.shape == (3, 6) and info["final_observation"].shape == (3, 6)


def test_bad_arguments():
    with pytest.raises(cpdip.InputError):
        CartPoleDouble(horizon=-1)
    with pytest.raises(cpdip.InputError):
        CartPoleDouble(angle_limit=4.0)
    with pytest.raises(cpdip.InputError):
        CartPoleDoubleVector(0)
    env = CartPoleDouble()
    env.reset(seed=0)
    with pytest.raises(cpdip.InputError, match="finite"):
        env.step([np.nan])


def test_it_subclasses_gymnasium_env_when_gymnasium_is_importable(tmp_path):
    # a stand-in gymnasium (Debian has none): the environment must take its
    # Env as the base and its spaces.Box for the spaces
    pkg = tmp_path / "gymnasium"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(textwrap.dedent("""
        import numpy as np
        from . import spaces
        class Env:
            np_random = None
            def reset(self, *, seed=None, options=None):
                self.np_random = np.random.default_rng(seed)
    """))
    (pkg / "spaces.py").write_text(textwrap.dedent("""
        import numpy as np
        class Box:
            def __init__(self, low, high, dtype=np.float32):
                self.low, self.high, self.dtype, self.shape = low, high, dtype, np.shape(low)
    """))
    code = textwrap.dedent("""
        import gymnasium, numpy as np, cpdip.env as e
        env = e.CartPoleDouble()
        assert isinstance(env, gymnasium.Env), type(env).__mro__
        assert isinstance(env.action_space, gymnasium.spaces.Box)
        a = env.reset(seed=4)[0]; b = env.reset(seed=4)[0]
        assert np.array_equal(a, b)
        print("ok")
    """)
    env = dict(os.environ)
    env["PYTHONPATH"] = f"{tmp_path}{os.pathsep}{env.get('PYTHONPATH', '')}"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=120)
    assert out.returncode == 0 and "ok" in out.stdout, out.stderr
