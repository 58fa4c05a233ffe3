from typing import Any, Dict, List

import numpy as np

from . import env as env
from ._cpdip import (
    Circuit as Circuit,
    InputError as InputError,
    Model as Model,
    NumericalError as NumericalError,
    Rig as Rig,
    RigSection as RigSection,
    Scenario as Scenario,
    SimulationResult as SimulationResult,
    __version__ as __version__,
    bryson as bryson,
    c2d as c2d,
    cluster as cluster,
    controllability as controllability,
    cost_matrix as cost_matrix,
    design as design,
    dlqr as dlqr,
    identify as identify,
    lqr as lqr,
    lqrd as lqrd,
    margins as margins,
    montecarlo as montecarlo,
    poles as poles,
    presets as presets,
    read_log as read_log,
    report as report,
    reproduce as reproduce,
    revision as revision,
    roa as roa,
    robustness as robustness,
    robustness_criteria as robustness_criteria,
    run as run,
    RunHandle as RunHandle,
    simulate as simulate,
    start as start,
    study_drive as study_drive,
    swingup_plan as swingup_plan,
    synth_swing as synth_swing,
    tune as tune,
)
from ._cpdip import ScenarioLike, RigLike, ArrayLike, Progress

class BatchResult:
    runs: List[Dict[str, Any]]
    count: int
    fell: int
    partial: bool
    skipped: int
    gain_index: np.ndarray
    th1_0: np.ndarray
    th2_0: np.ndarray
    fell_mask: np.ndarray
    def to_dict(self) -> Dict[str, Any]: ...
    def __len__(self) -> int: ...

def batch(scenario: ScenarioLike = "fig6", *, th1: ArrayLike = ..., th2: ArrayLike = ...,
          gains: ArrayLike = ..., params: RigLike = None, duration: float = ..., threads: int = 0,
          ideal: bool = False, progress: Progress = None) -> BatchResult:
    """`cpdip batch`: a grid of initial angles (rad) per gain, on all cores."""
