"""cpdip from Python: the cart-pole double inverted pendulum's models, circuits,
LQR design and simulator, over the same C++ library as the `cpdip` program.

Conventions (docs/CONVENTIONS.md): the state is [x, th1, th2, xd, th1d, th2d]
in m, rad, m/s, rad/s; angles from upright, counter-clockwise positive, th2
relative to link 1; the input u is the drive's command in V (1 V = 1 N on the
built-in rig) and the controller is u = -K (x_hat - x_ref). Bad input raises
cpdip.InputError (a ValueError) with the message the program prints.

    >>> import cpdip
    >>> A, B = cpdip.Model().linearize("upright")
    >>> K, P = cpdip.lqr(A, B, [10, 100, 2500, 0, 0.1, 0.1], 0.01)
    >>> run = cpdip.simulate("fig6")
    >>> run.state.shape, run.summary["caught"]
"""

from ._cpdip import (  # noqa: F401
    Circuit,
    InputError,
    Model,
    NumericalError,
    Rig,
    RigSection,
    Scenario,
    SimulationResult,
    __version__,
    bryson,
    c2d,
    cluster,
    controllability,
    cost_matrix,
    design,
    dlqr,
    lqr,
    lqrd,
    margins,
    poles,
    identify,
    montecarlo,
    presets,
    read_log,
    report,
    reproduce,
    revision,
    roa,
    robustness,
    robustness_criteria,
    run,
    RunHandle,
    simulate,
    start,
    study_drive,
    swingup_plan,
    synth_swing,
    tune,
)
from . import _calls, _cpdip  # noqa: E402
from . import env  # noqa: E402,F401

# the compiled functions with their signatures (inspect.signature, help) and
# refused calls explained: the misspelt keyword named, the argument of the
# wrong type named (cpdip._calls)
for _name in ("bryson", "c2d", "cluster", "controllability", "cost_matrix", "design", "dlqr", "lqr", "lqrd",
              "margins", "poles", "identify", "montecarlo", "presets", "read_log", "report", "reproduce",
              "roa", "robustness", "robustness_criteria", "run", "simulate", "start", "study_drive",
              "swingup_plan", "synth_swing", "tune"):
    globals()[_name] = _calls.wrap(getattr(_cpdip, _name))
for _cls in (Circuit, Model, Rig, RigSection, Scenario, SimulationResult):
    _calls.wrap_class(_cls)
_batch = _calls.wrap(_cpdip.batch, "batch")
del _name, _cls


def _rig_from_toml(text):
    """A read-only rig unpickled: a Rig of one's own."""
    return Rig.parse(text, "<pickle>")


# a read-only view pickles as the rig it shows (a compiled function cannot
# be pickled by reference: this one is Python's)
_cpdip.FrozenRig.__reduce__ = lambda self: (_rig_from_toml, (self.to_toml(False),))

__all__ = [
    "BatchResult",
    "Circuit",
    "InputError",
    "Model",
    "NumericalError",
    "Rig",
    "RigSection",
    "Scenario",
    "SimulationResult",
    "batch",
    "bryson",
    "c2d",
    "cluster",
    "controllability",
    "cost_matrix",
    "design",
    "env",
    "dlqr",
    "lqr",
    "lqrd",
    "margins",
    "poles",
    "identify",
    "montecarlo",
    "presets",
    "read_log",
    "report",
    "reproduce",
    "roa",
    "robustness",
    "robustness_criteria",
    "run",
    "RunHandle",
    "simulate",
    "start",
    "study_drive",
    "swingup_plan",
    "synth_swing",
    "tune",
]


class BatchResult:
    """The runs of a batch, as `cpdip batch --json`: `runs` (a list of each
    run's summary dict), `count`, `fell` (how many fell), `partial` and
    `skipped` (a batch stopped by Ctrl-C), and per run as numpy arrays
    `gain_index`, `th1_0`, `th2_0` (rad) and `fell_mask` (bool)."""

    def __init__(self, doc):
        self.runs = doc["runs"]
        self.count = doc["count"]
        self.fell = doc["fell"]
        self.partial = doc["partial"]
        self.skipped = doc["skipped"]
        arrays = doc["arrays"]
        self.gain_index = arrays["gain_index"]
        self.th1_0 = arrays["th1_0"]
        self.th2_0 = arrays["th2_0"]
        self.fell_mask = arrays["fell"]

    def to_dict(self):
        """The document `cpdip batch --json` prints."""
        return {
            "runs": self.runs,
            "count": self.count,
            "fell": self.fell,
            "partial": self.partial,
            "skipped": self.skipped,
        }

    def __len__(self):
        return self.count

    def __repr__(self):
        part = f", partial: {self.skipped} not run" if self.partial else ""
        return f"cpdip.BatchResult({self.count} runs, {self.fell} fell{part})"


def batch(scenario="fig6", **kwargs):
    """A grid of initial angles (th1 x th2, RADIANS) for each gain, on all
    cores, as `cpdip batch`; returns a BatchResult. Ctrl-C stops it and
    returns the runs done so far (partial = True). See
    help(cpdip._cpdip.batch)."""
    return BatchResult(_batch(scenario, **kwargs))


batch.__signature__ = _calls.signature_of(_cpdip.batch).replace(
    return_annotation="cpdip.BatchResult")
