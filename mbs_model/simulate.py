"""Simulation of the multibody model: fixed-step explicit RK with a step-halving accuracy check.

Why this solver: the road enters as a function of time inside the tire force laws, so the
model is a plain ODE2 system without constraints, which explicit solvers integrate exactly
as written. A fixed step lands every sensor sample on the 0.01 s output grid (adaptive
DOPRI5/ODE23 do not) and bounds the work in advance (no hang at a minimum step size).

Why the check: fixed-step RK can be silently wrong at extreme parameters (exponents well
below 1 make the force law's slope infinite at zero; light axles make the system stiff).
Every result is therefore computed twice, at h and at 2h; the run is accepted when

    dRMS(h, 2h) <= rtol * RMS(h) + atol      and
    max_i |a_i(h) - a_i(2h)| <= series_atol,

where dRMS is |RMS(h) - RMS(2h)| made robust against cancellation (`rms_change`). Both
left-hand sides bound the error of the h result for any method order >= 1
(err(h) ~ |X(h) - X(2h)| / (2**p - 1)); the power-law forces are not smooth at zero
deflection, so RK44's RMS error does not shrink as h**4 but erratically, roughly as h**2:
measured on 38 study points, the actual error reached 1.15x the undivided estimate, so the
estimate is not divided by 2**p - 1 (Richardson) and is a guide, not a strict bound.
Otherwise the step is halved (comparing with the previous run) up to `max_refinements` times, then the run is reported failed with the
estimate, never as a number. A step that is unstable (non-finite result at h or 2h) is
halved in the same way. The default first step, 1.25 ms, is the largest at which almost
every point of the study passes (at 2.5 ms against 5 ms hardly any does).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import exudyn as exu
import numpy as np

from firetruck_core import REAR_ROAD, OutputGrid, ParameterSet, Response, SolverStats, failed, rms_of
from firetruck_core.metrics import T_START_SLACK

from .truck import METHODS, USER_FUNCTIONS, Diverged, SolveFailed, Truck

MODEL = "mbs"
KINEMATICS = "exact"  # a body-fixed marker moves with sin(phi): the MBS has no small-angle option


@dataclass(frozen=True)
class Settings:
    """What to simulate and how (the same model options as analytic_model.Settings).

    Model options: `gravity` (gravity with static pre-load), `rear_road` ("as-written" or
    "zero-before-delay"), `rms_t_start` (seconds of start-up discarded from the RMS).
    Exudyn: `user_functions` ("symbolic": C++ expression trees, default; "python"), the
    explicit `method` ("RK44", "RK67") and its fixed `step_size` (must divide the output
    step); x_m'' from the suspension force sensors, or with `end_of_step_accelerations` from
    the body's acceleration sensor at one more RHS evaluation per step (same values to
    round-off). `REFERENCE` holds the previous default (1 ms, end-of-step accelerations),
    the slower path that tests compare the default against. Accuracy check (see module
    doc): `rtol`/`atol` on the RMS, `series_atol` on the
    acceleration series, `max_refinements` step halvings; `accuracy_check=False` runs once
    at `step_size` without any check (the solver record says so). Budgets over all runs of
    one call: `max_steps` and `max_wall_s` (exceeded = failed).
    """

    gravity: bool = False
    rear_road: str = "as-written"
    grid: OutputGrid = field(default_factory=OutputGrid)
    rms_t_start: float = 0.0
    user_functions: str = "symbolic"
    method: str = "RK44"
    step_size: float = 1.25e-3
    end_of_step_accelerations: bool = False
    rtol: float = 1e-6
    atol: float = 1e-12
    series_atol: float = 1e-4
    max_refinements: int = 3
    accuracy_check: bool = True
    max_steps: int = 1_000_000
    max_wall_s: float = 600.0

    def __post_init__(self):
        if not isinstance(self.gravity, bool):
            raise ValueError(f"gravity = {self.gravity!r} must be True or False")
        if self.rear_road not in REAR_ROAD:
            raise ValueError(f"rear_road {self.rear_road!r} is not one of {', '.join(REAR_ROAD)}")
        if self.user_functions not in USER_FUNCTIONS:
            raise ValueError(f"user_functions {self.user_functions!r} is not one of "
                             f"{', '.join(USER_FUNCTIONS)}")
        if self.method not in METHODS:
            raise ValueError(f"method {self.method!r} is not one of {', '.join(METHODS)} "
                             "(fixed-step explicit Exudyn solvers)")
        dt = self.grid.dt
        per_sample = dt / self.step_size if self.step_size > 0 else math.nan
        if not (math.isfinite(self.step_size) and 0 < self.step_size <= dt
                and abs(per_sample - round(per_sample)) < 1e-9 * per_sample):
            raise ValueError(f"step_size = {self.step_size!r} must be in (0, {dt:g}] s and divide "
                             f"the output step dt = {dt:g} s a whole number of times")
        if not (isinstance(self.rtol, (int, float)) and math.isfinite(self.rtol)
                and 0 < self.rtol < 1):
            raise ValueError(f"rtol = {self.rtol!r} must be finite and in (0, 1) "
                             "(relative RMS tolerance of the accuracy check)")
        for name in ("atol", "series_atol"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0 (m/s^2)")
        if not (isinstance(self.max_refinements, int) and 0 <= self.max_refinements <= 10):
            raise ValueError(f"max_refinements = {self.max_refinements!r} must be an integer "
                             "in [0, 10]")
        if not isinstance(self.end_of_step_accelerations, bool):
            raise ValueError(f"end_of_step_accelerations = {self.end_of_step_accelerations!r} "
                             "must be True or False")
        if not isinstance(self.accuracy_check, bool):
            raise ValueError(f"accuracy_check = {self.accuracy_check!r} must be True or False")
        if not (isinstance(self.max_steps, int) and self.max_steps >= 1):
            raise ValueError(f"max_steps = {self.max_steps!r} must be an integer >= 1")
        if not (math.isfinite(self.max_wall_s) and self.max_wall_s > 0):
            raise ValueError(f"max_wall_s = {self.max_wall_s!r} must be finite and > 0")
        if not (math.isfinite(self.rms_t_start) and 0 <= self.rms_t_start < self.grid.t_end):
            raise ValueError(f"rms_t_start = {self.rms_t_start!r} must be in "
                             f"[0, t_end = {self.grid.t_end:g}) s")

    def solver_record(self) -> dict:
        """The solver part of a result's provenance (the run adds what it used)."""
        return {"library": "exudyn", "exudyn_version": exu.__version__,
                "solver": "MainSolverExplicit", "method": self.method,
                "step_size": self.step_size, "user_functions": self.user_functions,
                "end_of_step_accelerations": self.end_of_step_accelerations,
                "road": "prescribed u(t), u'(t) inside the tire force laws",
                "accuracy_check": self.accuracy_check, "rtol": self.rtol, "atol": self.atol,
                "series_atol": self.series_atol, "max_refinements": self.max_refinements,
                "max_steps": self.max_steps, "max_wall_s": self.max_wall_s,
                "gravity": self.gravity, "rear_road": self.rear_road,
                "rms_t_start": self.rms_t_start, "grid": asdict(self.grid)}


# The previous default, kept as the reference path: Settings(**REFERENCE).
REFERENCE = {"step_size": 1e-3, "end_of_step_accelerations": True}


# One Exudyn system per user-function kind and process, re-parameterised for every run
# (a fresh SystemContainer per run leaks memory with symbolic user functions).
_TRUCKS: dict[tuple, Truck] = {}


def truck(user_functions: str = "symbolic", gravity: bool = False,
          rear_road: str = "as-written") -> Truck:
    """This process's system for the given user-function kind and model options (built on
    first use; the options decide which terms the force laws contain)."""
    key = (user_functions, gravity, rear_road)
    if key not in _TRUCKS:
        _TRUCKS[key] = Truck(*key)
    return _TRUCKS[key]


RMS_BLOCKS = 10


def rms_change(fine, coarse, t_start: float) -> float:
    """Bound on |RMS(fine) - RMS(coarse)|, robust to errors that cancel over the record.

    The RMS record is cut into RMS_BLOCKS blocks and the changes of their sums of squares
    are added in absolute value: to first order this bounds the change of the RMS from
    above, and a step-size error cannot hide by cancelling between early and late blocks.
    """
    keep = fine[0] >= t_start - T_START_SLACK
    a, b = fine[2][keep], coarse[2][keep]
    if fine[3] == 0.0:
        return abs(coarse[3])
    change = sum(abs(np.sum(x * x) - np.sum(y * y))
                 for x, y in zip(np.array_split(a, RMS_BLOCKS), np.array_split(b, RMS_BLOCKS)))
    return change / (2.0 * a.size * fine[3])


def simulate(params: ParameterSet, settings: Settings | None = None) -> Response:
    """Simulate the multibody model; see `Settings` and the module doc for the accuracy check."""
    settings = settings or Settings()
    solver = settings.solver_record()
    stats = SolverStats()
    start = time.perf_counter()
    grid = settings.grid

    def fail(reason: str) -> Response:
        stats.wall_s = time.perf_counter() - start
        return failed(MODEL, KINEMATICS, params, solver, reason, stats)

    system = truck(settings.user_functions, settings.gravity, settings.rear_road)
    system.set_parameters(params, settings.gravity, settings.rear_road)

    def run(h: float):
        """One integration at step h within the budgets: (time, states, acc, rms)."""
        n_steps = int(round(grid.t_end / h))
        if stats.steps + n_steps > settings.max_steps:
            raise SolveFailed(f"step budget exceeded: a run at h = {h:g} s needs {n_steps} "
                              f"steps, {settings.max_steps - stats.steps} of max_steps = "
                              f"{settings.max_steps} left")
        elapsed = time.perf_counter() - start
        if stats.steps and elapsed * (1 + n_steps / stats.steps) > settings.max_wall_s:
            raise SolveFailed(f"wall-time budget exceeded: a run at h = {h:g} s would end "
                              f"after max_wall_s = {settings.max_wall_s:g} s")
        t, Y, acc, steps, evaluations, wall = system.run(settings.method, h, grid.t_end, grid.dt,
                                                         settings.end_of_step_accelerations)
        stats.steps += steps
        stats.function_evaluations += evaluations
        if time.perf_counter() - start > settings.max_wall_s:
            raise SolveFailed(f"wall-time budget exceeded: {settings.max_wall_s:g} s "
                              f"at h = {h:g} s")
        return t, Y, acc, rms_of(t, acc, settings.rms_t_start)

    def attempt(h: float):
        """run(h), or None when the fixed step is unstable there (a smaller one may not be)."""
        tried.append(h)
        try:
            return run(h)
        except Diverged as exc:
            diverged[h] = str(exc)
            return None

    tried, diverged = [], {}
    try:
        h = settings.step_size
        fine = attempt(h)
        if not settings.accuracy_check and fine is None:
            raise SolveFailed(diverged[h])
        if settings.accuracy_check:
            coarse = attempt(2.0 * h)
            previous = None  # normalised estimate of the previous level
            for refinement in range(settings.max_refinements + 1):
                if fine is None or coarse is None:
                    # Unstable at h or 2h: not accurate, no rate to judge by; halve.
                    converged, previous = False, None
                    solver["accuracy"] = {"step_size": h, "compared_with": 2.0 * h,
                                          "passed": False,
                                          "diverged": diverged.get(h) or diverged[2.0 * h]}
                    if refinement == settings.max_refinements:
                        break
                    h /= 2.0
                    coarse, fine = fine, attempt(h)
                    continue
                rms_estimate = rms_change(fine, coarse, settings.rms_t_start)
                series_estimate = float(np.max(np.abs(fine[2] - coarse[2])))
                # > 1 means not accurate enough: how far from the tolerances we are
                norm = max(rms_estimate / (settings.rtol * fine[3] + settings.atol),
                           series_estimate / settings.series_atol)
                converged = bool(norm <= 1.0)
                solver["accuracy"] = {
                    "step_size": h, "compared_with": 2.0 * h,
                    "rms_estimate": float(rms_estimate),
                    "rms_estimate_rel": float(rms_estimate / fine[3]) if fine[3] > 0 else 0.0,
                    "series_estimate": series_estimate, "passed": converged}
                if converged or refinement == settings.max_refinements:
                    break
                if previous is not None:
                    # Hopeless at the observed rate even with every halving left (with a
                    # margin of 10: the estimates are noisy near the tolerance): stop now.
                    rate = norm / previous
                    left = settings.max_refinements - refinement
                    if norm * rate ** left > 10.0:
                        solver["accuracy"]["halving_rate"] = rate
                        break
                previous = norm
                h /= 2.0
                coarse, fine = fine, attempt(h)
            solver["steps_tried"] = tried
            if not converged and "diverged" in solver["accuracy"]:
                return fail(f"unstable at the smallest step tried (after {len(tried) - 2} step "
                            f"halvings, max_refinements = {settings.max_refinements}): "
                            f"{solver['accuracy']['diverged']}")
            if not converged:
                a = solver["accuracy"]
                return fail(f"accuracy check failed after {len(tried) - 2} step halvings "
                            f"(max_refinements = {settings.max_refinements}): at h = {h:g} s "
                            f"the RMS changes by "
                            f"{a['rms_estimate_rel']:.3g} (relative; rtol = {settings.rtol:g}) "
                            f"and the acceleration series by up to {a['series_estimate']:.3g} "
                            f"m/s^2 (series_atol = {settings.series_atol:g}) against h = "
                            f"{2 * h:g} s" + (f"; stopped early, the estimate changes by a factor "
                                              f"{a['halving_rate']:.2g} per halving, too slow for the halvings left"
                                              if "halving_rate" in a else ""))
        solver["steps_tried"] = tried
        solver["step_size"] = h
    except SolveFailed as exc:
        solver["steps_tried"] = tried
        return fail(str(exc))

    t, Y, acc, value = fine
    stats.wall_s = time.perf_counter() - start
    return Response(model=MODEL, kinematics=KINEMATICS, params=params, solver=solver,
                    status="ok", time=t, body_acceleration=acc, states=Y, rms=value,
                    stats=stats)
