"""Simulation of the reference ODE with scipy's integrators."""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.integrate import DOP853, LSODA, RK23, RK45, BDF, Radau

from . import equations, fast
from firetruck_core import Drive, OutputGrid, ParameterSet, Response, SolverStats, failed
from firetruck_core.metrics import metrics_of
from firetruck_core.road import RoadSpec

METHODS = {"DOP853": DOP853, "RK45": RK45, "RK23": RK23, "Radau": Radau, "BDF": BDF,
           "LSODA": LSODA}
BACKENDS = ("numba", "scipy")  # numba: the compiled DOP853 of fast.py; scipy: any METHODS


@dataclass(frozen=True)
class Settings:
    """What to simulate and how.

    Model options: `kinematics` ("small-angle", the paper's, or "exact"),
    `gravity` (gravity with static pre-load), `rear_road` ("as-written" or
    "zero-before-delay"), `rms_t_start` (seconds of start-up discarded from the
    RMS; 0 = the spec's whole record), `linear_core` (the regularisation of
    exponents below 1 described in `equations`; 0 = off, the spec's model), `road`
    (firetruck_core.road.RoadSpec: the spec's sine by default, an ISO 8608 class or a
    measured profile).
    Solver: `backend` "numba" (compiled DOP853, the default) or "scipy" (any of
    METHODS through scipy's OdeSolver classes), tolerances, and the budgets that
    stop a run that crawls (`max_steps`, `max_wall_s`).
    """

    kinematics: str = "small-angle"
    gravity: bool = False
    rear_road: str = "as-written"
    grid: OutputGrid = field(default_factory=OutputGrid)
    rms_t_start: float = 0.0
    linear_core: float = 0.0
    road: RoadSpec = field(default_factory=RoadSpec)
    method: str = "DOP853"
    backend: str = "numba"
    rtol: float = 1e-9
    atol: float = 1e-12
    max_steps: int = 2_000_000
    max_wall_s: float = 600.0

    def __post_init__(self):
        if self.kinematics not in equations.KINEMATICS:
            raise ValueError(f"kinematics {self.kinematics!r} is not one of "
                             f"{', '.join(equations.KINEMATICS)}")
        if self.rear_road not in equations.REAR_ROAD:
            raise ValueError(f"rear_road {self.rear_road!r} is not one of "
                             f"{', '.join(equations.REAR_ROAD)}")
        if self.method not in METHODS:
            raise ValueError(f"method {self.method!r} is not one of {', '.join(METHODS)}")
        if self.backend not in BACKENDS:
            raise ValueError(f"backend {self.backend!r} is not one of {', '.join(BACKENDS)}")
        if self.backend == "numba" and self.method != "DOP853":
            raise ValueError(f"method {self.method!r} needs backend 'scipy' "
                             "(the numba backend is DOP853 only)")
        # Tolerances beyond these bounds are round-off (below) or meaningless (above).
        for name, low, high in (("rtol", 1e-14, 0.1), ("atol", 1e-20, 1e-2)):
            value = getattr(self, name)
            if not (math.isfinite(value) and low <= value <= high):
                raise ValueError(f"{name} = {value!r} must be in [{low:g}, {high:g}]")
        if not (math.isfinite(self.max_wall_s) and 0 < self.max_wall_s <= 1e7):
            raise ValueError(f"max_wall_s = {self.max_wall_s!r} must be in (0, 1e7] s")
        if not (0 <= self.rms_t_start < self.grid.t_end):
            raise ValueError(f"rms_t_start = {self.rms_t_start!r} must be in [0, t_end)")
        if not (math.isfinite(self.linear_core) and 0 <= self.linear_core <= 1e-2):
            raise ValueError(f"linear_core = {self.linear_core!r} must be in [0, 0.01] (m, m/s)")
        # the compiled solver counts steps in a 64-bit integer
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) \
                or not 1 <= self.max_steps <= 10**12:
            raise ValueError(f"max_steps = {self.max_steps!r} must be a whole number in [1, 1e12]")

    def solver_record(self) -> dict:
        """The solver part of a result's provenance."""
        library = "scipy" if self.backend == "scipy" else "analytic_model.fast (numba)"
        return {"library": library, "backend": self.backend, "method": self.method, "rtol": self.rtol, "atol": self.atol,
                "max_steps": self.max_steps, "max_wall_s": self.max_wall_s,
                "gravity": self.gravity, "rear_road": self.rear_road,
                "rms_t_start": self.rms_t_start, "linear_core": self.linear_core,
                "road": self.road.text(), "road_seed": self.road.seed,
                "grid": asdict(self.grid)}


def integrate_scipy(q: np.ndarray, t_grid: np.ndarray, settings: Settings):
    """Solve the ODE onto the output grid with scipy (dense output at each grid time).

    Returns (states, stats, reason); reason is "" on success.
    """
    y0 = np.zeros(8)
    Y = np.empty((t_grid.size, 8))
    Y[0] = y0
    stats = SolverStats()
    start = time.perf_counter()
    solver = METHODS[settings.method](lambda t, y: equations.rhs(t, y, q), 0.0, y0,
                                      t_grid[-1], rtol=settings.rtol, atol=settings.atol)
    filled = 1
    reason = ""
    while solver.status == "running":
        message = solver.step()
        stats.steps += 1
        if solver.status == "failed":
            reason = f"{settings.method} failed at t = {solver.t:.6g} s: {message}"
            break
        if not np.all(np.isfinite(solver.y)):
            reason = f"non-finite state at t = {solver.t:.6g} s"
            break
        # Grid points passed in this step: evaluate the step's dense output there.
        last = np.searchsorted(t_grid, solver.t, side="right")
        if last > filled:
            Y[filled:last] = solver.dense_output()(t_grid[filled:last]).T
            filled = last
        if stats.steps >= settings.max_steps:
            reason = f"step budget exceeded: {stats.steps} steps by t = {solver.t:.6g} s"
            break
        if stats.steps % 256 == 0 and time.perf_counter() - start > settings.max_wall_s:
            reason = (f"wall-time budget exceeded: {settings.max_wall_s:g} s "
                      f"by t = {solver.t:.6g} s")
            break
    stats.function_evaluations = int(solver.nfev)
    stats.wall_s = time.perf_counter() - start
    if not reason and filled < t_grid.size:
        reason = f"solver stopped at t = {solver.t:.6g} s before the end of the grid"
    return Y, stats, reason


def simulate(params: ParameterSet, settings: Settings | None = None) -> Response:
    """Simulate the reference ODE; see `Settings` for the options."""
    settings = settings or Settings()
    road = settings.road.road(params)
    try:
        Drive.of(params, settings.rear_road, road).check_covers(settings.grid.t_end)
    except ValueError as exc:
        return failed("analytic", settings.kinematics, params, settings.solver_record(), str(exc))
    q = equations.pack(params, settings.kinematics, settings.gravity, settings.rear_road,
                       settings.linear_core, road)
    t_grid = settings.grid.times()
    if settings.backend == "numba":
        Y, stats, reason = fast.integrate_compiled(q, t_grid, settings.rtol, settings.atol,
                                                   settings.max_steps, settings.max_wall_s)
    else:
        Y, stats, reason = integrate_scipy(q, t_grid, settings)
    solver = settings.solver_record()
    if reason:
        return failed("analytic", settings.kinematics, params, solver, reason, stats)
    acc = equations.body_acceleration_series(t_grid, Y, q)
    if not np.all(np.isfinite(acc)):
        return failed("analytic", settings.kinematics, params, solver,
                      "non-finite body acceleration", stats)
    metrics = metrics_of(t_grid, acc, settings.rms_t_start)
    return Response(model="analytic", kinematics=settings.kinematics, params=params,
                    solver=solver, status="ok", time=t_grid, body_acceleration=acc, states=Y,
                    rms=metrics["rms"], metrics=metrics, stats=stats)
