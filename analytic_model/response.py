"""The response type both models return, and the simulation settings they share."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .parameters import ParameterSet

STATE_NAMES = ("x_m", "phi", "x_f", "x_r", "x_m_dot", "phi_dot", "x_f_dot", "x_r_dot")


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


def rms(values: np.ndarray) -> float:
    """Root mean square, spec section 5."""
    return float(np.sqrt(np.mean(np.square(values))))


@dataclass
class SolverStats:
    steps: int = 0
    function_evaluations: int = 0
    wall_s: float = 0.0


@dataclass
class Response:
    """The result of one simulation: what the sweep engine and the report read.

    `status` is "ok" or "failed"; when failed, `reason` says why and `rms` is None
    (never a number that could be mistaken for a result).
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
    stats: SolverStats = field(default_factory=SolverStats)
    error_estimate: float | None = None  # the run's estimated relative RMS error (None: unknown)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def wall_s(self) -> float:
        return self.stats.wall_s

    def summary(self) -> dict:
        """JSON-ready record: the CLI's `simulate --json` object."""
        return {
            "model": self.model,
            "kinematics": self.kinematics,
            "status": self.status,
            "reason": self.reason,
            "rms": self.rms,
            "error_estimate": self.error_estimate,
            "params": self.params.to_dict(),
            "param_set": self.params.name,
            "solver": self.solver,
            "stats": asdict(self.stats),
            "wall_s": self.stats.wall_s,
        }


def failed(model: str, kinematics: str, params: ParameterSet, solver: dict, reason: str,
           stats: SolverStats | None = None) -> Response:
    return Response(model=model, kinematics=kinematics, params=params, solver=solver,
                    status="failed", reason=reason, stats=stats or SolverStats())
