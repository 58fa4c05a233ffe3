"""A Gymnasium-style environment of the rig: the cart-pole double inverted
pendulum balanced upright by commands in volts, one sample period (1 ms on
the paper's rig) per step.

    env = cpdip.env.CartPoleDouble()          # the built-in rig, fig6's scenario
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step([0.5])

The observation is the state [x, th1, th2, xd, th1d, th2d] (m, rad, m/s,
rad/s): the true state, or with signal_chain=True what the controller sees
(the encoders' counts, the scenario's measurement noise and eq 32's filters).
The action is the drive's command u in V (one number, or a sequence or
array of one), clipped to +-max_voltage (10 V).
The reward is minus the paper's LQR stage cost, -(x'Qx + R u^2) Ts, with
Q = diag(10, 100, 2500, 0, 0.1, 0.1) and R = 0.01. An episode terminates by
the simulator's own fall verdict (the same function as `cpdip simulate`'s):
|th1| or the top link's absolute angle |th1 + th2| beyond the angle limit
(30 deg, in radians here as every angle of the environment), the cart off
its rail, or a state no longer finite; info['fell_reason'] says which, as
the simulator's summary does. It is truncated at the horizon (10 s).

CartPoleDouble subclasses gymnasium.Env when gymnasium is importable, and
works the same without it. CartPoleDoubleVector steps N rigs in lockstep on
the batch's SIMD lanes (bit for bit N single environments).
"""

import numpy as np

from . import _cpdip

try:  # pragma: no cover - depends on what is installed
    import gymnasium as _gym
    from gymnasium import spaces as _spaces

    _Base = _gym.Env
except ImportError:  # the same environment without gymnasium
    _gym = None
    _spaces = None
    _Base = object

__all__ = ["Box", "CartPoleDouble", "CartPoleDoubleVector"]

Q_DIAGONAL = np.array([10.0, 100.0, 2500.0, 0.0, 0.1, 0.1])
R_WEIGHT = 0.01


class Box:
    """gymnasium.spaces.Box's few members, when gymnasium is not installed:
    low, high, shape, dtype, sample() and contains()."""

    def __init__(self, low, high, dtype=np.float64, seed=None):
        self.low = np.asarray(low, dtype=dtype)
        self.high = np.asarray(high, dtype=dtype)
        self.shape = self.low.shape
        self.dtype = np.dtype(dtype)
        self._rng = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)

    def sample(self):
        low = np.where(np.isfinite(self.low), self.low, -1.0)
        high = np.where(np.isfinite(self.high), self.high, 1.0)
        return self._rng.uniform(low, high).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def __repr__(self):
        return f"Box({self.low}, {self.high}, {self.shape}, {self.dtype})"


def _command(action, n):
    # n commands (V) from a number, a sequence or an array of n finite numbers
    try:
        u = np.asarray(action, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise _cpdip.InputError(
            f"action: expected {n} command{'s' if n > 1 else ''} (V), got {action!r}") from None
    if u.size != n:
        raise _cpdip.InputError(
            f"action: expected {n} command{'s' if n > 1 else ''} (V), got {u.size} values")
    if not np.all(np.isfinite(u)):
        raise _cpdip.InputError(f"action: expected finite commands (V), got {u.tolist()}")
    return u


def _box(low, high):
    if _spaces is not None:
        return _spaces.Box(np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64),
                           dtype=np.float64)
    return Box(low, high)


class _Core:
    """What the single and the vectorised environment share."""

    def _setup(self, scenario, num_envs, signal_chain, horizon, angle_limit, init_noise, lockstep):
        self.scenario = scenario
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise _cpdip.InputError(
                f"num_envs = {num_envs!r}: expected a whole number of environments from 1 to 2^20")
        self._plants = _cpdip._Plants(scenario, int(num_envs), signal_chain, lockstep)
        self.rig = self._plants.rig
        self.period = self._plants.period
        self.max_voltage = self._plants.max_voltage
        self.rail = self._plants.rail
        if angle_limit is None:
            angle_limit = self._plants.angle_limit
        if not (horizon > 0 and np.isfinite(horizon)):
            raise _cpdip.InputError(f"horizon = {horizon}: expected a finite time > 0 s")
        if not (0 < angle_limit <= np.pi):
            raise _cpdip.InputError(f"angle_limit = {angle_limit}: expected 0 < angle_limit <= pi rad")
        self._plants.set_angle_limit(float(angle_limit))
        if not (init_noise >= 0 and np.isfinite(init_noise)):
            raise _cpdip.InputError(f"init_noise = {init_noise}: expected a finite half-width >= 0 rad")
        self.horizon = float(horizon)
        self.max_steps = int(round(horizon / self.period))
        self.angle_limit = float(angle_limit)
        self.init_noise = float(init_noise)
        self.signal_chain = bool(signal_chain)
        inf = np.inf
        # the observation's bounds: the positions within what terminates an
        # episode (an estimate may overshoot the true state by its noise:
        # twice the limits), the rates unbounded
        self._obs_low = np.array([-2 * self.rail, -2 * angle_limit, -2 * angle_limit, -inf, -inf, -inf])
        self._obs_high = -self._obs_low

    def _initial_state(self, rng, options):
        if options and "x0" in options:
            return np.asarray(options["x0"], dtype=np.float64)
        x0 = np.zeros(6)
        x0[1:3] = rng.uniform(-self.init_noise, self.init_noise, size=2)
        return x0

    def _verdict(self):
        # the simulator's fall verdict on each rig's true state: (fell (N,),
        # {i: its reason} for the rigs that fell)
        return self._plants.verdict()

    def _cost(self, x, u):
        return ((x * x) @ Q_DIAGONAL + R_WEIGHT * u * u) * self.period


class CartPoleDouble(_Core, _Base):
    """One rig. scenario: a preset's name (default 'fig6'), a scenario file or
    a cpdip.Scenario (its rig, drive, sensors and noise); signal_chain: the
    observation through the encoders, noise and eq 32's filters; horizon: the
    episode's length, s; angle_limit: the fall angle of the simulator's
    verdict on |th1| and |th1 + th2|, rad (default the scenario's, 30 deg;
    off the rail and a non-finite state end it too); init_noise: the
    initial angles drawn uniformly within +-init_noise rad of upright.
    Every angle here is in radians."""

    metadata = {"render_modes": []}

    def __init__(self, scenario="fig6", *, signal_chain=False, horizon=10.0,
                 angle_limit=None, init_noise=0.05):
        self._setup(scenario, 1, signal_chain, horizon, angle_limit, init_noise, lockstep=False)
        self.observation_space = _box(self._obs_low, self._obs_high)
        self.action_space = _box([-self.max_voltage], [self.max_voltage])
        self._rng = np.random.default_rng()
        self._steps = 0
        self._done = True

    def reset(self, *, seed=None, options=None):
        """(observation, info). The same seed gives the same episode: the
        initial angles and the measurement noise both come from it.
        options={'x0': [...]} starts from a given state."""
        if _gym is not None:
            super().reset(seed=seed)
            self._rng = self.np_random
        elif seed is not None or not hasattr(self, "_seeded"):
            self._rng = np.random.default_rng(seed)
        self._seeded = True
        x0 = self._initial_state(self._rng, options)
        noise_seed = int(self._rng.integers(0, 2**63))
        self._plants.reset(0, x0, noise_seed)
        self._steps = 0
        self._done = False
        self._obs = self._plants.observation()[0].copy()
        self._state = self._plants.states()[0]
        return self._obs.copy(), {"state": self._state, "t": 0.0}

    def step(self, action):
        """One period under the command `action` (V: a number, or a sequence
        or array of one; clipped to the drive's limit): (observation, reward,
        terminated, truncated, info). A terminated step's info has
        'fell_reason', the simulator's words. A step whose state is no
        longer finite terminates with the last finite observation and
        state (never NaN) and the cost of that state under `action`."""
        if self._done:
            raise _cpdip.InputError("step after the episode ended: call reset() first")
        u = float(np.clip(_command(action, 1)[0], -self.max_voltage, self.max_voltage))
        self._plants.step(np.array([u]))
        self._steps += 1
        reason = self._verdict()[1].get(0)
        x = self._plants.states()[0]
        obs = self._plants.observation()[0].copy()
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(obs))):
            x, obs = self._state, self._obs.copy()  # the last finite ones
        self._state, self._obs = x, obs
        terminated = reason is not None
        truncated = not terminated and self._steps >= self.max_steps
        self._done = terminated or truncated
        cost = float(self._cost(x, u))
        info = {"state": x, "u": u, "t": self._steps * self.period, "cost": cost}
        if terminated:
            info["fell_reason"] = reason
        return obs, -cost, terminated, truncated, info


class CartPoleDoubleVector(_Core):
    """N rigs (num_envs, a whole number) stepped together, in lockstep on the
    batch's SIMD lanes (the same numbers as N CartPoleDouble, bit for bit),
    with CartPoleDouble's arguments (angles in radians). reset() comes
    first; reset(seed=s) seeds environment i with s + i, as Gymnasium's
    vector environments do. An environment that ends is reset at once (its
    final observation in info['final_observation'], masked by
    info['_final_observation']; the verdict's words in
    info['fell_reason'], None where it goes on)."""

    def __init__(self, num_envs, scenario="fig6", *, signal_chain=False, horizon=10.0,
                 angle_limit=None, init_noise=0.05):
        self._setup(scenario, num_envs, signal_chain, horizon, angle_limit, init_noise,
                    lockstep=True)
        self.num_envs = int(num_envs)
        self.single_observation_space = _box(self._obs_low, self._obs_high)
        self.single_action_space = _box([-self.max_voltage], [self.max_voltage])
        n = self.num_envs
        self.observation_space = _box(np.tile(self._obs_low, (n, 1)), np.tile(self._obs_high, (n, 1)))
        self.action_space = _box(np.full((n, 1), -self.max_voltage), np.full((n, 1), self.max_voltage))
        self._rngs = [np.random.default_rng() for _ in range(n)]
        self._steps = np.zeros(n, dtype=np.int64)
        self._started = False

    def _reset_one(self, i, options):
        x0 = self._initial_state(self._rngs[i], options)
        self._plants.reset(i, x0, int(self._rngs[i].integers(0, 2**63)))
        self._steps[i] = 0

    def reset(self, *, seed=None, options=None):
        """(observations (N, 6), info)."""
        for i in range(self.num_envs):
            if seed is not None:
                self._rngs[i] = np.random.default_rng(seed + i)
            self._reset_one(i, options)
        self._started = True
        self._obs = self._plants.observation()
        self._state = self._plants.states()
        return self._obs.copy(), {"state": self._state.copy()}

    def step(self, actions):
        """Commands (N,) or (N, 1), V: (observations (N, 6), rewards (N,),
        terminated (N,), truncated (N,), info). A rig whose state is no
        longer finite terminates with its last finite observation and state."""
        if not self._started:
            raise _cpdip.InputError("step before reset(): call reset() first")
        u = np.clip(_command(actions, self.num_envs), -self.max_voltage, self.max_voltage)
        self._plants.step(u)
        self._steps += 1
        terminated, reasons = self._verdict()
        x = self._plants.states()
        obs = self._plants.observation()
        bad = ~(np.isfinite(x).all(axis=1) & np.isfinite(obs).all(axis=1))
        x[bad] = self._state[bad]  # the last finite ones
        obs[bad] = self._obs[bad]
        truncated = ~terminated & (self._steps >= self.max_steps)
        rewards = -self._cost(x, u)
        why = [None] * self.num_envs
        for i, text in reasons.items():
            why[i] = text
        info = {"state": x, "u": u, "fell_reason": why}
        done = terminated | truncated
        if done.any():
            info["final_observation"] = obs.copy()
            info["_final_observation"] = done.copy()
            for i in np.flatnonzero(done):
                self._reset_one(i, None)
            obs = self._plants.observation()
            x = self._plants.states()
        self._obs, self._state = obs.copy(), x.copy()
        return obs, rewards, terminated, truncated, info
