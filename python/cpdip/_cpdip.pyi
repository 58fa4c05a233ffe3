"""Type stubs of cpdip's compiled part (python/src/*.cpp): what an editor
completes. Units: SI throughout (m, rad, s, kg, N, V); the state is
[x, th1, th2, xd, th1d, th2d]; u = -K (x - x_ref) in V."""

import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
PathLike = Union[str, "os.PathLike[str]"]
RigLike = Union["Rig", PathLike, None]
ScenarioLike = Union[str, "os.PathLike[str]", "Scenario", None]
Progress = Union[None, bool, Callable[..., Any]]

__version__: str
revision: str
mpi_built: bool

def cluster() -> Dict[str, Any]:
    """{'rank', 'size', 'mpi'}: this process' place in an MPI job."""

class InputError(ValueError):
    """Bad input: the message the `cpdip` program prints (which file, key or
    argument, what value, what was expected)."""

class NumericalError(ArithmeticError):
    """A computation that failed (a Riccati equation without a stabilising
    solution, a non-finite result)."""

class RigSection:
    """One section of a rig ([cart], [link1], ...): its keys as attributes
    (SI units); setting one checks it as a rig file does (InputError)."""
    def __getattr__(self, key: str) -> Any: ...
    def __setattr__(self, key: str, value: Any) -> None: ...
    def to_dict(self) -> Dict[str, Any]: ...

class FrozenRig(Rig):
    """A read-only view of the rig a Model, a Scenario or an environment
    holds: setting a key raises InputError saying how to change it; copy()
    gives a Rig of one's own."""

class Rig:
    """The physical rig. Rig() is the built-in rig (rigs/paper.toml); every
    key of a rig file is an attribute: rig.gravity (m/s^2), rig.cart.mass
    (kg), rig.link1.com (m), rig.link2.friction (N m s/rad),
    rig.actuator.max_voltage (V), rig.rail.half_travel (m), ..."""
    name: str
    gravity: float
    friction_model: str
    assumptions: List[str]
    cart: RigSection
    link1: RigSection
    link2: RigSection
    circuit: RigSection
    encoders: RigSection
    filters: RigSection
    actuator: RigSection
    rail: RigSection
    def __init__(self) -> None: ...
    @staticmethod
    def load(path: PathLike) -> Rig:
        """A rig file (TOML); InputError with the file, line and key of every problem."""
    @staticmethod
    def parse(text: str, source: str = "<string>") -> Rig: ...
    def to_toml(self, commented: bool = True) -> str:
        """The rig as a rig file (`cpdip params`)."""
    def save(self, path: PathLike) -> None: ...
    def copy(self) -> Rig: ...
    def get(self, key: str) -> Any:
        """A qualified key's value: 'link1.mass' (kg), 'gravity' (m/s^2)."""
    def set(self, key: str, value: Any) -> None: ...
    @staticmethod
    def keys() -> List[str]: ...
    @staticmethod
    def schema() -> List[Dict[str, Any]]:
        """Each key's symbol, SI unit, meaning and valid range."""
    def to_dict(self) -> Dict[str, Any]: ...

class FrozenRig(Rig):
    """A read-only view of the rig a Model, a Scenario or an environment
    holds: setting a key raises InputError saying how to change it; copy()
    gives a Rig of one's own."""

class Circuit:
    """An equivalent circuit: L (H), 1/C (1/F), R (Ohm), A, B, S."""
    mode: str
    equilibrium: str
    inductance: np.ndarray
    elastance: np.ndarray
    resistance: np.ndarray
    A: np.ndarray
    B: np.ndarray
    to_mechanical: np.ndarray
    warnings: List[str]
    elements: Dict[str, Dict[str, Any]]
    def to_dict(self) -> Dict[str, Any]: ...
    def netlist(self, x0: ArrayLike = ..., t_stop: float = 0.5, t_step: float = 0.001,
                source_e: float = 0.0, output_file: str = "cpdip_tran.txt") -> str:
        """The ngspice netlist of a transient from x0 (m, rad, m/s, rad/s), t_stop and t_step in s, E in V."""

class Model:
    """The rig's dynamics: the Euler-Lagrange model and its Brayton-Moser form."""
    rig: Rig
    damping_matrix: np.ndarray
    def __init__(self, rig: RigLike = None) -> None: ...
    def derivative(self, x: ArrayLike, F: ArrayLike = 0.0) -> np.ndarray:
        """dx/dt for a state (6,) and a force (N), or states (N, 6) and forces (N,)."""
    def bm_derivative(self, x: ArrayLike, F: ArrayLike = 0.0) -> np.ndarray:
        """dx/dt through the Brayton-Moser equations (eq 16)."""
    def step(self, x: ArrayLike, F: ArrayLike, h: float) -> np.ndarray:
        """One RK4 step of h s under a constant force F (N)."""
    def mass_matrix(self, q: ArrayLike) -> np.ndarray: ...
    def linearize(self, equilibrium: str = "upright") -> Tuple[np.ndarray, np.ndarray]:
        """(A 6x6, B 6x1) about 'upright', 'down', 'up-down' or 'down-up'."""
    def eigenvalues(self, equilibrium: str = "upright") -> np.ndarray: ...
    @staticmethod
    def equilibrium_state(equilibrium: str = "upright") -> np.ndarray: ...
    def kinetic_energy(self, x: ArrayLike) -> Union[float, np.ndarray]:
        """T, J."""
    def potential_energy(self, x: ArrayLike) -> Union[float, np.ndarray]:
        """V, J (zero with both links horizontal)."""
    def energy(self, x: ArrayLike) -> Union[float, np.ndarray]:
        """T + V, J."""
    def dissipated_power(self, x: ArrayLike) -> Union[float, np.ndarray]:
        """The friction's power, W."""
    def to_bm(self, x: ArrayLike) -> Tuple[np.ndarray, np.ndarray]: ...
    def from_bm(self, i: ArrayLike, v: ArrayLike) -> np.ndarray: ...
    def mixed_potential(self, x: ArrayLike, E: float = 0.0) -> float: ...
    def circuit(self, mode: str = "exact", equilibrium: str = "upright") -> Circuit: ...

def lqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
    """(K, P), two values: the continuous LQR (MATLAB's [K, S] = lqr(A, B, Q, R)
    without E; python-control's lqr returns (K, S, E): E is poles(A, B, K))."""
def dlqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
    """(K, P), two values: the discrete LQR on the discrete A, B (MATLAB's dlqr)."""
def c2d(A: ArrayLike, B: ArrayLike, Ts: float) -> Tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd): the continuous system sampled with a zero-order hold at Ts
    (s), as MATLAB's c2d(sys, Ts, 'zoh'): what poles, margins and cost_matrix
    take with Ts > 0."""
def lqrd(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, Ts: float) -> Tuple[np.ndarray, np.ndarray]:
    """(K, P): the plant sampled with a zero-order hold at Ts (s), then dlqr."""
def bryson(max_errors: Sequence[float], u_max: float = 10.0) -> Tuple[np.ndarray, np.ndarray]:
    """(Q, R) by Bryson's rule."""
def poles(A: ArrayLike, B: ArrayLike, K: ArrayLike, Ts: float = 0.0) -> np.ndarray:
    """eig(A - B K); with Ts > 0, A and B are the discrete system (c2d)."""
def margins(A: ArrayLike, B: ArrayLike, K: ArrayLike, Ts: float = 0.0) -> Dict[str, Any]:
    """The margins at the plant input (inf: unbounded; *_db keys in dB); with
    Ts > 0, A and B are the discrete system (c2d)."""
def controllability(A: ArrayLike, B: ArrayLike) -> Dict[str, Any]: ...
def cost_matrix(A: ArrayLike, B: ArrayLike, K: ArrayLike, Q: ArrayLike, R: ArrayLike,
                Ts: float = 0.0) -> Optional[np.ndarray]: ...
def design(*, rig: RigLike = None, model: str = "el", q: Optional[ArrayLike] = None, r: float = 0.01,
           bryson: Optional[Sequence[float]] = None, umax: float = 10.0, discrete: bool = False,
           Ts: float = 0.001, gain: Optional[ArrayLike] = None, x0: Optional[ArrayLike] = None,
           actuator: str = "") -> Dict[str, Any]:
    """`cpdip lqr --json` as a dict."""

def presets() -> List[str]: ...

class Scenario:
    name: str
    assumptions: List[str]
    rig: Rig
    gain: np.ndarray
    x_ref: np.ndarray
    x0: np.ndarray
    duration: float
    period: float
    seed: int
    noise_variance: np.ndarray
    swingup: bool
    def __init__(self, preset: str = "fig6") -> None: ...
    @staticmethod
    def load(path: PathLike) -> Scenario: ...
    @staticmethod
    def parse(text: str, source: str = "<string>", base_dir: str = ".") -> Scenario: ...
    def to_toml(self, commented: bool = True) -> str: ...
    def copy(self) -> Scenario: ...

class SimulationResult:
    """Read-only numpy views of the run's samples, and its summary."""
    t: np.ndarray
    state: np.ndarray
    estimate: np.ndarray
    measured: np.ndarray
    u: np.ndarray
    summary: Dict[str, Any]
    fell: bool
    caught: bool
    final_state: np.ndarray
    def __len__(self) -> int: ...

def simulate(scenario: ScenarioLike = "fig6", *, params: RigLike = None, gain: Optional[ArrayLike] = None,
             x0: Optional[ArrayLike] = None, duration: Optional[float] = None, ideal: bool = False,
             seed: Optional[int] = None, record: bool = True) -> SimulationResult:
    """`cpdip simulate`: a preset, a scenario file or a Scenario."""
def batch(scenario: ScenarioLike = "fig6", *, th1: ArrayLike = ..., th2: ArrayLike = ...,
          gains: Optional[ArrayLike] = None, params: RigLike = None, duration: Optional[float] = None,
          threads: int = 0, ideal: bool = False, progress: Progress = None) -> Dict[str, Any]: ...
def roa(scenario: ScenarioLike = "fig6", *, ray: Optional[ArrayLike] = None,
        plane: Optional[Sequence[str]] = None, range: Optional[ArrayLike] = None,
        grid: Optional[Sequence[int]] = None, tolerance: float = 0.001, points: int = 15,
        max_scale: float = 256.0, params: RigLike = None, gain: Optional[ArrayLike] = None,
        ideal: bool = False, horizon: Optional[float] = None, fall_angle: float = 90.0,
        settle_angle: float = 1.0, settle_cart: float = 0.05, threads: int = 0,
        progress: Progress = None) -> Dict[str, Any]:
    """`cpdip roa --json`: angles in deg, the cart's settle band in m, horizon in s."""
def montecarlo(scenario: ScenarioLike = "fig6", *, samples: int, uncertainty: Union[Dict[str, float], str],
               seed: int = 1, params: RigLike = None, gain: Optional[ArrayLike] = None, ideal: bool = False,
               horizon: Optional[float] = None, fall_angle: float = 90.0, settle_angle: float = 1.0,
               settle_cart: float = 0.05, threads: int = 0, progress: Progress = None) -> Dict[str, Any]: ...
def robustness(scenario: ScenarioLike = "fig6", *, criteria: Union[None, str, Sequence[str]] = None,
               points: int = 21, params: RigLike = None, gain: Optional[ArrayLike] = None,
               ideal: bool = False, horizon: Optional[float] = None, fall_angle: float = 90.0,
               settle_angle: float = 1.0, settle_cart: float = 0.05, threads: int = 0,
               progress: Progress = None) -> Dict[str, Any]: ...
def robustness_criteria() -> List[str]: ...
def tune(scenario: ScenarioLike = "fig6", *, objective: str = "roa", budget: int = 40,
         rays: Optional[ArrayLike] = None, tolerance: float = 0.01, samples: int = 100,
         uncertainty: Union[None, Dict[str, float], str] = None, seed: int = 1, params: RigLike = None,
         gain: Optional[ArrayLike] = None, ideal: bool = False, horizon: Optional[float] = None,
         fall_angle: float = 90.0, settle_angle: float = 1.0, settle_cart: float = 0.05,
         threads: int = 0, progress: Progress = None) -> Dict[str, Any]: ...
def identify(record: Union[PathLike, ArrayLike], *, period: float = 0.0, mass: Optional[float] = None,
             com: Optional[float] = None, g: float = 9.80665, experiment: str = "", rig: RigLike = None,
             units: str = "rad", counts_per_rev: int = 0, offset: float = 0.0,
             extra_starts: int = 1) -> Dict[str, Any]:
    """`cpdip identify --json`: J (kg m^2), b (N m s/rad), with 't', 'measured', 'fitted'."""
def reproduce(*, rig: RigLike = None) -> Tuple[Dict[str, Any], str]:
    """`cpdip reproduce`: (the --json document, the text)."""
def report(out: PathLike = "report", *, rig: RigLike = None, basin_grid: int = 41) -> Dict[str, Any]:
    """`cpdip report`: OUT/report.html and its CSV files."""
def study_drive(*, rig: RigLike = None) -> Dict[str, Any]:
    """`cpdip study drive --json`: which speed-mode drives make Figs 3 and 6 hold together."""
def synth_swing(experiment: str = "elbow-locked", *, rig: RigLike = None, release_deg: float = 90.0,
                delay: float = 0.0, duration: float = 20.0, rate: float = 1000.0, noise_std: float = 0.0,
                counts_per_rev: Optional[int] = None, J: Optional[float] = None, b: Optional[float] = None,
                seed: int = 1) -> Dict[str, Any]: ...
def run(scenario: ScenarioLike = "fig6", *, params: RigLike = None, duration: Optional[float] = None,
        plant: str = "sim", log: Optional[PathLike] = None, arm: str = "", arm_window: float = 5.0,
        max_overruns: int = 20, silence_limit: int = 20, realtime: bool = True, priority: int = 80,
        cpu: int = -1) -> Dict[str, Any]:
    """`cpdip run --json`: the controller in real time; plant 'sim' or 'udp://HOST:PORT', duration s, arm_window deg."""
class RunHandle:
    """A real-time run in the background (cpdip.start): tune it while it runs (docs/tuning.md)."""
    @property
    def running(self) -> bool: ...
    def get(self) -> Dict[str, Any]:
        """The parameters in force, {name: value}."""
    def set(self, values: Dict[str, Any]) -> Dict[str, Any]:
        """One change of {name: value}, checked; the values in force; InputError when refused."""
    def stop(self) -> None:
        """Asks the loop to stop (0 V)."""
    def result(self) -> Dict[str, Any]:
        """Waits for the end; the run's document, as cpdip.run's."""
def start(scenario: ScenarioLike = "fig6", *, params: RigLike = None, duration: Optional[float] = None,
          plant: str = "sim", log: Optional[PathLike] = None, arm: str = "", arm_window: float = 5.0,
          max_overruns: int = 20, silence_limit: int = 20, realtime: bool = True, priority: int = 80,
          cpu: int = -1, rearm: bool = False) -> RunHandle:
    """cpdip.run in the background: a RunHandle whose get() and set() tune the running loop."""
def read_log(path: PathLike) -> Dict[str, Any]:
    """A runtime log's columns as numpy arrays."""
def swingup_plan(*, rig: RigLike = None, duration: float = 3.0, min_time: bool = False,
                 intervals: int = 150, max_link_rate: float = 10.0, max_cart_speed: Optional[float] = None,
                 rail_margin: float = 0.1, voltage_headroom: float = 1.0) -> Dict[str, Any]:
    """The swing-up's plan: 't' (s), 'x' (N, 6), 'u' (V)."""

class _Plants:
    num_envs: int
    period: float
    max_voltage: float
    lockstep: bool
    rail: float
    angle_limit: float
    rig: Rig
    def __init__(self, scenario: ScenarioLike, num_envs: int, signal_chain: bool, lockstep: bool = True) -> None: ...
    def reset(self, i: int, x0: ArrayLike, seed: int) -> None: ...
    def step(self, u: ArrayLike) -> None: ...
    def observation(self) -> np.ndarray: ...
    def states(self) -> np.ndarray: ...
    def set_angle_limit(self, rad: float) -> None: ...
    def verdict(self) -> Tuple[np.ndarray, Dict[int, str]]:
        """The simulator's fall verdict on each rig: (fell (N,), {i: reason})."""
