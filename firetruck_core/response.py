"""The output grid and the response type both models return."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field

import numpy as np

from .parameters import ParameterSet

STATE_NAMES = ("x_m", "phi", "x_f", "x_r", "x_m_dot", "phi_dot", "x_f_dot", "x_r_dot")
STATE_UNITS = ("m", "rad", "m", "m", "m/s", "rad/s", "m/s", "m/s")
OUTPUT_NAME = "x_m_ddot"  # the body acceleration x_m'', m/s^2: the spec's output
UNITS = {**dict(zip(STATE_NAMES, STATE_UNITS)), OUTPUT_NAME: "m/s²"}  # for axis labels
# What a run can end as. "uncertain": it has a result, but its accuracy check did not reach
# the accuracy asked for (the result carries its error estimate, a wider error bar).
STATUSES = ("ok", "uncertain", "failed")
WITH_RESULT = ("ok", "uncertain")  # the statuses of a run that has a result


@dataclass(frozen=True)
class OutputGrid:
    """The sample grid of spec section 5: 0..t_end every dt (5001 samples by default)."""

    t_end: float = 50.0
    dt: float = 0.01

    def __post_init__(self):
        if not (math.isfinite(self.t_end) and self.t_end > 0):
            raise ValueError(f"t_end = {self.t_end!r} must be finite and > 0 (s)")
        if not (math.isfinite(self.dt) and 0 < self.dt <= self.t_end):
            raise ValueError(f"dt = {self.dt!r} must be finite and in (0, t_end] (s)")
        n = self.t_end / self.dt
        if abs(n - round(n)) > 1e-9 * n:
            raise ValueError(f"t_end = {self.t_end!r} must be a whole multiple of dt = {self.dt!r}")

    @property
    def n_samples(self) -> int:
        return int(round(self.t_end / self.dt)) + 1

    def times(self) -> np.ndarray:
        return np.arange(self.n_samples) * self.dt


@dataclass
class SolverStats:
    steps: int = 0
    function_evaluations: int = 0
    wall_s: float = 0.0


@dataclass
class Response:
    """The result of one simulation: what the engine, the report and a notebook read.

    `status` is "ok", "uncertain" or "failed". When failed, `reason` says why and `rms`
    is None (never a number that could be mistaken for a result). "uncertain": the run
    has its result, but its accuracy check did not reach the accuracy asked for
    (`accuracy_reached`); its `error_estimate` says by how much. `error_estimate` is the
    run's estimated relative error of `rms` (None where the model gives none). `ok` is
    True for a run that has a result (ok or uncertain).

    A model sets "ok" or "failed"; "uncertain" follows from what it records of its
    accuracy check (`solver`, `error_estimate`), whenever it is read: a model may fill
    in its solver record after making the response.
    """

    model: str
    kinematics: str
    params: ParameterSet
    solver: dict
    status: str
    reason: str = ""
    time: np.ndarray | None = None
    body_acceleration: np.ndarray | None = None  # x_m'' at each sample, m/s^2
    states: np.ndarray | None = None  # shape (n_samples, 8), columns STATE_NAMES
    rms: float | None = None  # m/s^2
    error_estimate: float | None = None  # estimated relative error of rms (None: unknown)
    metrics: dict = field(default_factory=dict)  # firetruck_core.metrics.METRICS, when ok
    stats: SolverStats = field(default_factory=SolverStats)

    @property
    def ok(self) -> bool:
        """Whether the run has a result (status "ok" or "uncertain")."""
        return self.status in WITH_RESULT

    @property
    def uncertain(self) -> bool:
        """Whether the run has a result whose accuracy check did not reach the accuracy
        asked for."""
        return self.status == "uncertain"

    @property
    def accuracy_reached(self) -> bool | None:
        """Whether the run's accuracy check reached the accuracy asked for (None where the
        run records no check): see `accuracy_reached`."""
        return accuracy_reached(self.solver, self.error_estimate)

    @property
    def wall_s(self) -> float:
        return self.stats.wall_s

    def state(self, name: str) -> np.ndarray:
        """One state's time series by its name in STATE_NAMES, e.g. `r.state("phi")`."""
        if name not in STATE_NAMES:
            raise ValueError(f"unknown state {name!r}; states: {', '.join(STATE_NAMES)}")
        self._require_series()
        return self.states[:, STATE_NAMES.index(name)]

    def to_pandas(self):
        """The time series as a DataFrame indexed by time (s): the eight states and x_m''."""
        import pandas as pd

        self._require_series()
        frame = pd.DataFrame(self.states, columns=list(STATE_NAMES),
                             index=pd.Index(self.time, name="time_s"))
        frame[OUTPUT_NAME] = self.body_acceleration
        return frame

    def plot(self, names=(OUTPUT_NAME,), ax=None, **line_options):
        """Plot x_m'' (or the given states) against time on `ax` (a new figure if None).

        Returns the axes. The caller's pyplot backend is used; nothing is switched.
        """
        self._require_series()
        if ax is None:
            import matplotlib.pyplot as plt

            ax = plt.figure().add_subplot()
        label = line_options.pop("label", self.model)
        for name in names:
            y = self.body_acceleration if name == OUTPUT_NAME else self.state(name)
            ax.plot(self.time, y, label=f"{label}: {name}" if len(names) > 1 else label,
                    **line_options)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(", ".join(f"{n} [{UNITS[n]}]" for n in names))
        ax.legend()
        return ax

    def _require_series(self) -> None:
        if not self.ok or self.states is None:
            raise ValueError(f"this {self.model} run has no time series "
                             f"(status {self.status}: {self.reason or 'no data'})")

    def summary(self) -> dict:
        """JSON-ready record: the CLI's `simulate --json` object."""
        return {
            "model": self.model,
            "kinematics": self.kinematics,
            "status": self.status,
            "reason": self.reason,
            "rms": self.rms,
            "error_estimate": self.error_estimate,
            "accuracy_reached": self.accuracy_reached,
            "metrics": self.metrics,
            "params": self.params.to_dict(),
            "param_set": self.params.name,
            "solver": self.solver,
            "stats": asdict(self.stats),
            "wall_s": self.stats.wall_s,
        }


def _status(self) -> str:
    said = self.__dict__["_status"]
    if said == "ok" and accuracy_reached(self.solver, self.error_estimate) is False:
        return "uncertain"
    return said


def _set_status(self, value: str) -> None:
    self.__dict__["_status"] = value


# The dataclass's `status` field read through the accuracy check: the model's own "ok"
# becomes "uncertain" when its record says the check did not reach the accuracy asked for.
Response.status = property(_status, _set_status, doc="ok, uncertain or failed (see Response)")


def accuracy_reached(solver, error_estimate) -> bool | None:
    """Whether a run's accuracy check reached the accuracy asked for, from the run's solver
    record; None where it records no check.

    How the models record it:

    - the MBS (both paths): ``solver["accuracy"]`` is the check's record with ``passed``
      (True or False); the stiff path returns its result also when the error it can bound
      exceeds the accuracy, with ``passed`` False;
    - the analytic model's stiff path (``solver["path"] == "stiff"``): ``solver["accuracy"]``
      is the accuracy asked for, and the run's ``error_estimate`` the continuation's bound
      (or the tolerance check's), which is above it when the continuation stopped before
      converging.

    The analytic model's explicit path has no check: its estimate is the worst error
    measured at its tolerance, not a comparison with the accuracy, so it is not judged.
    """
    if not isinstance(solver, Mapping):
        return None
    check = solver.get("accuracy")
    if isinstance(check, Mapping):
        passed = check.get("passed")
        return passed if isinstance(passed, bool) else None
    if solver.get("path") == "stiff" and _number(check) and _number(error_estimate):
        return error_estimate <= check
    return None


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def failed(model: str, kinematics: str, params: ParameterSet, solver: dict, reason: str,
           stats: SolverStats | None = None) -> Response:
    return Response(model=model, kinematics=kinematics, params=params, solver=solver,
                    status="failed", reason=reason, stats=stats or SolverStats())
