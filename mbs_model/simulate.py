"""Simulation of the multibody model: two paths, chosen per run, each with an accuracy check.

explicit  fixed-step explicit RK (RK44) on the spec's force laws, with a step-halving accuracy
          check (below). The default wherever the force-law exponents allow it.
stiff     the spec's model as the limit DELTA -> 0 of the model with a linear core of width
          DELTA (`truck.core_values`), for force-law exponents well below 1 (and for runs the
          explicit check refuses): a DELTA continuation, then step halving at the last DELTA;
          the run returns the last RMS with `error_estimate` (see `_stiff`).

Which path runs (`choose_path`) follows from the force-law exponents and from the explicit
path failing its check, never from which parameter is varied; it is recorded in
`Response.solver` ("path", "path_reason").

Why the explicit path: the road enters as a function of time inside the tire force laws, so the
model is a plain ODE2 system without constraints, which explicit solvers integrate exactly
as written. A fixed step lands every sensor sample on the 0.01 s output grid (adaptive
DOPRI5/ODE23 do not) and bounds the work in advance (no hang at a minimum step size).

Why the check: fixed-step RK can be silently wrong at extreme parameters (exponents well
below 1 make the force law's slope infinite at zero; light axles make the system stiff).
Every result is therefore computed twice, at h and at 2h; the run is accepted when

    dRMS(h, 2h) <= accuracy * RMS(h) + atol      and
    max_i |a_i(h) - a_i(2h)| <= series_atol,

where dRMS is |RMS(h) - RMS(2h)| made robust against cancellation (`rms_change`), and after
a halving at least the previous comparison's dRMS / 4 (HALVING_FALL: errors at h and 2h that
happen to agree must not pass as convergence). Both
left-hand sides bound the error of the h result for any method order >= 1
(err(h) ~ |X(h) - X(2h)| / (2**p - 1)); the power-law forces are not smooth at zero
deflection, so RK44's RMS error does not shrink as h**4 but erratically, roughly as h**2:
measured on 38 study points, the actual error reached 1.15x the undivided estimate, so the
estimate is not divided by 2**p - 1 (Richardson) and is a guide, not a strict bound; it is
the run's `error_estimate`.
Otherwise the step is halved (comparing with the previous run) up to `max_refinements`
times, then the run is reported failed with the estimate, never as a number (with path
"auto", after at least one halving, it goes to the stiff path instead). A step that is
unstable (non-finite result at h or 2h) is halved in the same way. The first step follows
from the accuracy (FIRST_STEP): 1.25 ms at the default 1e-6, the largest at which almost
every point of the study passes (at 2.5 ms against 5 ms hardly any does); 5 ms at the study's
1e-5, with the series tolerance scaled with the accuracy.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import exudyn as exu
import numpy as np

from firetruck_core import (REAR_ROAD, Drive, OutputGrid, ParameterSet, Response, SolverStats,
                            failed, rms_of)
from firetruck_core.metrics import T_START_SLACK, metrics_of
from firetruck_core.road import RoadSpec

from .truck import (DAMPER_LAWS, MAX_LINEAR_CORE, METHODS, POWER_LAWS, SPRING_LAWS,
                    USER_FUNCTIONS, Diverged, SolveFailed, Truck, core_frequency, window_size)

MODEL = "mbs"
KINEMATICS = "exact"  # a body-fixed marker moves with sin(phi): the MBS has no small-angle option
PATHS = ("auto", "explicit", "stiff")

# Measured choices of the stiff path (figures: python benchmarks/bench_mbs.py --region-only).
STIFF_BELOW = 0.6  # auto: the stiff path when the smallest force-law exponent is below this
# The continuation, 1e-4 m (m/s) down to 1e-7 for the implicit trapezoidal rule (at
# d_rs = 0.11, DELTA = 1e-8 took 860k steps and 9.5M Newton iterations for 50 s, 261 s,
# against 2 s at 1e-7; at 1e-9 Newton failed at its minimum step); for RK44 on spring cores
# from 1e-3 (its step falls as DELTA**((1 - n)/2): the cheap extra level lets three levels,
# the least that bound the DELTA error, fit the step budget at small exponents) to 1e-8.
DELTAS = {"RK44": (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8), "trapezoidal": (1e-4, 1e-5, 1e-6, 1e-7)}
# RK44 on a spring core: the first step resolves its oscillation, omega * h <= this (RK44 is
# stable to 2.8; at s_fs = 0.39, DELTA = 1e-6 the RMS error was 2.5e-5 at omega * h = 1.1,
# 1e-6 at 0.28; the step check halves from here).
CORE_STEP_PHASE = 1.0
# Stiff path step check: when the acceleration series at h and 2h differ by more than this
# fraction of the RMS (RMS of the difference / RMS), the runs are outside the range where an
# RMS change estimates the error (at s_rs = 0.0725, DELTA 1e-6, RK44 at 31 and 62 us: series
# 2.7 m/s^2 apart, RMS change 1.1e-2, the difference from the analytic model 3.9e-2); that
# spread, which bounds |RMS(h) - RMS(2h)| (triangle inequality), is then the step error bar.
NON_ASYMPTOTIC = 0.1
# Spring cores: the continuation ends at a level (from the third on, its differences falling)
# whose DELTA error (`_delta_error`) is at most 1/SETTLED of its step error (`_step_error`,
# the comparison against 2h, run after that level) when that step error is beyond the
# accuracy: a further level costs at least as much again (its step can only be smaller) and
# lowers the bar by at most 1/SETTLED at the same step; in practice the finer levels' bars
# were often wider (their cores are stiffer). Measured on the spring rows at 5, 10, .. 60 %
# (python benchmarks/bench_mbs.py --region-sample 5:60:5 --baseline <main>, one process at
# a time, alternating): walls 0.63x (s_fs 0.75, s_rs 0.55, s_ft 0.58, s_rt 0.68, with the
# per-law cores), bars e.g. s_ft 30 % 3.6e-2 -> 2.9e-3, s_rs 40 % 8.3e-4 -> 2.7e-4, wider
# at s_rs 5 % 5.6e-2 -> 1.2e-1, s_ft 40 % 2.9e-3 -> 1.0e-2, s_rt 50 % 2.5e-3 -> 6.4e-3.
SETTLED = 4.0
# The explicit path's first step and series tolerance when not given, from `accuracy` (RK44's
# RMS error falls roughly as h**2 here; measured on 43 study points, 50 s, against the
# analytic model at rtol 1e-10: at 1.25 ms at most 1.8e-7 off, at 5 ms at most 3.8e-6 except
# where the check halves anyway, python benchmarks/bench_mbs.py): 1.25 ms below an accuracy
# of 1e-5, 5 ms from 1e-5 on (the study's). The series tolerance is 100 * accuracy m/s^2
# (1e-4 at the default 1e-6): at 5 ms the series of nominal-like points differ from 10 ms by
# about 8e-4 m/s^2.
FIRST_STEP = ((1e-5, 5e-3), (0.0, 1.25e-3))  # (accuracy from, first step)
# max_refinements not given: halvings down to this step whatever the first (1.25 ms / 8).
FINEST_STEP = 1.5625e-4
SERIES_ATOL_PER_ACCURACY = 100.0  # m/s^2
# An order-2 method's RMS difference shrinks by about 4 per step halving: a faster fall is two
# errors that happen to agree (lambda at 5 %: RMS 8.7e-6 off at 2.5 ms, 1.2e-5 at 1.25 ms,
# differing by 3e-6), so after a halving the estimate is at least the previous one / 4.
HALVING_FALL = 4.0


@dataclass(frozen=True)
class Settings:
    """What to simulate and how (the same model options as analytic_model.Settings).

    Model options: `gravity` (gravity with static pre-load), `rear_road` ("as-written" or
    "zero-before-delay"), `road` (firetruck_core.road.RoadSpec: the spec's sine by default,
    an ISO 8608 class or a measured profile, as the analytic model's), `rms_t_start`
    (seconds of start-up discarded from the RMS),
    `linear_core` (DELTA > 0: each force law with exponent below 1 is the straight line
    through 0 that meets it at |x| = DELTA, a stated regularisation, on either path, without
    continuation; 0 = the spec's laws, reached on the stiff path as the limit DELTA -> 0).
    Exudyn: `user_functions` ("symbolic": C++ expression trees, default; "python").
    `path`: "auto" (`choose_path`, the default), "explicit" or "stiff" (module doc).
    Explicit path: `method` ("RK44", "RK67") and its fixed first `step_size` (must divide
    the output step; not given: from `accuracy`, FIRST_STEP); x_m'' from the suspension
    force sensors, or with `end_of_step_accelerations` from the body's acceleration sensor
    at one more RHS evaluation per step (same values to round-off). `REFERENCE` holds the
    previous default (1 ms, end-of-step accelerations), the slower path that tests compare
    the default against. Accuracy (module doc): `accuracy` is the relative RMS error a run
    aims at (the explicit check's tolerance on the RMS, with `atol`, and the stiff path's
    stopping tolerance), `series_atol` the explicit check's tolerance on the acceleration
    series (not given: SERIES_ATOL_PER_ACCURACY * accuracy), `max_refinements` the step
    halvings of the explicit check (not given: down to FINEST_STEP, 3 from 1.25 ms, 5 from
    5 ms); `accuracy_check=False` runs the explicit path once at `step_size` without any
    check (the solver record says so).
    Stiff path: `stiff_step`, the first step of its integrator (must divide the output
    step), and `stiff_refinements`, the step halvings of its check after the comparison
    against 2h (each doubles the cost of the run before; the default 2 ends the implicit
    trapezoidal rule at 0.125 ms; none for RK44 on spring cores, see `_step_error`). Budgets
    over all runs of one call: `max_steps` and `max_wall_s` (exceeded = failed, or on the
    stiff path: the continuation stops where it is, see `_stiff`).
    """

    gravity: bool = False
    rear_road: str = "as-written"
    grid: OutputGrid = field(default_factory=OutputGrid)
    rms_t_start: float = 0.0
    linear_core: float = 0.0
    road: RoadSpec = field(default_factory=RoadSpec)
    user_functions: str = "symbolic"
    path: str = "auto"
    method: str = "RK44"
    step_size: float | None = None
    end_of_step_accelerations: bool = False
    accuracy: float = 1e-6
    atol: float = 1e-12
    series_atol: float | None = None
    max_refinements: int | None = None
    accuracy_check: bool = True
    stiff_step: float = 5e-4
    stiff_refinements: int = 2
    max_steps: int = 3_000_000
    max_wall_s: float = 600.0

    def __post_init__(self):
        if not (isinstance(self.accuracy, (int, float)) and math.isfinite(self.accuracy)
                and 0 < self.accuracy < 1):
            raise ValueError(f"accuracy = {self.accuracy!r} must be finite and in (0, 1) "
                             "(relative RMS tolerance of the accuracy check)")
        if self.step_size is None:  # from the accuracy (FIRST_STEP)
            object.__setattr__(self, "step_size",
                               next(h for a, h in FIRST_STEP if self.accuracy >= a))
        if self.max_refinements is None and isinstance(self.step_size, (int, float)) \
                and self.step_size > 0:  # down to FINEST_STEP
            object.__setattr__(self, "max_refinements",
                               max(0, round(math.log2(self.step_size / FINEST_STEP))))
        if self.series_atol is None:
            object.__setattr__(self, "series_atol",  # rounded: 1e-4, not 9.999999999999999e-05
                               float(f"{SERIES_ATOL_PER_ACCURACY * self.accuracy:.12g}"))
        if not isinstance(self.gravity, bool):
            raise ValueError(f"gravity = {self.gravity!r} must be True or False")
        if self.rear_road not in REAR_ROAD:
            raise ValueError(f"rear_road {self.rear_road!r} is not one of {', '.join(REAR_ROAD)}")
        if not isinstance(self.road, RoadSpec):
            raise ValueError(f"road = {self.road!r} must be a firetruck_core.road.RoadSpec "
                             "(firetruck_core.road.parse_road('sine' | 'iso8608:CLASS' | "
                             "'csv:FILE'))")
        if self.user_functions not in USER_FUNCTIONS:
            raise ValueError(f"user_functions {self.user_functions!r} is not one of "
                             f"{', '.join(USER_FUNCTIONS)}")
        if self.path not in PATHS:
            raise ValueError(f"path {self.path!r} is not one of {', '.join(PATHS)}")
        if self.method not in METHODS:
            raise ValueError(f"method {self.method!r} is not one of {', '.join(METHODS)} "
                             "(fixed-step explicit Exudyn solvers)")
        dt = self.grid.dt
        for name in ("step_size", "stiff_step"):
            h = getattr(self, name)
            per_sample = dt / h if isinstance(h, (int, float)) and h > 0 else math.nan
            if not (math.isfinite(per_sample) and 0 < h <= dt
                    and abs(per_sample - round(per_sample)) < 1e-9 * per_sample):
                raise ValueError(f"{name} = {h!r} must be in (0, {dt:g}] s and divide "
                                 f"the output step dt = {dt:g} s a whole number of times")
        if not (isinstance(self.linear_core, (int, float)) and math.isfinite(self.linear_core)
                and 0 <= self.linear_core <= MAX_LINEAR_CORE):
            raise ValueError(f"linear_core = {self.linear_core!r} must be in "
                             f"[0, {MAX_LINEAR_CORE:g}] (m, m/s; 0 = the spec's force laws)")
        for name in ("atol", "series_atol"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0 (m/s^2)")
        for name in ("max_refinements", "stiff_refinements"):
            value = getattr(self, name)
            if not (isinstance(value, int) and 0 <= value <= 10):
                raise ValueError(f"{name} = {value!r} must be an integer in [0, 10]")
        if not isinstance(self.end_of_step_accelerations, bool):
            raise ValueError(f"end_of_step_accelerations = {self.end_of_step_accelerations!r} "
                             "must be True or False")
        if not isinstance(self.accuracy_check, bool):
            raise ValueError(f"accuracy_check = {self.accuracy_check!r} must be True or False")
        if self.path == "stiff" and not self.accuracy_check:
            raise ValueError("accuracy_check = False needs path 'explicit' or 'auto' (the "
                             "stiff path's continuation and step check are its result)")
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
                "road": self.road.text(), "road_seed": self.road.seed,
                "road_input": "prescribed u(t), u'(t) inside the tire force laws",
                "path": self.path, "linear_core": self.linear_core,
                "accuracy_check": self.accuracy_check, "accuracy": self.accuracy,
                "atol": self.atol, "series_atol": self.series_atol,
                "max_refinements": self.max_refinements, "stiff_step": self.stiff_step,
                "stiff_refinements": self.stiff_refinements,
                "max_steps": self.max_steps, "max_wall_s": self.max_wall_s,
                "gravity": self.gravity, "rear_road": self.rear_road,
                "rms_t_start": self.rms_t_start, "grid": asdict(self.grid)}
# The previous default, kept as the reference path: Settings(**REFERENCE).
REFERENCE = {"step_size": 1e-3, "end_of_step_accelerations": True}


# One Exudyn system per user-function kind and process, re-parameterised for every run
# (a fresh SystemContainer per run leaks memory with symbolic user functions).
_TRUCKS: dict[tuple, Truck] = {}


def truck(user_functions: str = "symbolic", gravity: bool = False,
          rear_road: str = "as-written", cores: tuple[str, ...] = (), window: int = 0) -> Truck:
    """This process's system for the given user-function kind and model options (built on
    first use; the options decide which terms the force laws contain; `cores`: the exponents
    whose laws have the linear core, for the stiff path and a fixed `linear_core`
    (`exponents_below_one`); `window`: 0 for the sine road, else a sampled profile read
    through windows of that many spline pieces)."""
    key = (user_functions, gravity, rear_road, tuple(cores), window)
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


def exponents_below_one(params: ParameterSet, laws=POWER_LAWS) -> list[str]:
    """Names of the exponents of `laws` that are below 1 (those laws get a linear core)."""
    return [n for _, n in laws if params[n] < 1.0]


def choose_path(params: ParameterSet, settings: Settings) -> tuple[str, str]:
    """The path a run starts on, and why (recorded in the result).

    "auto" takes the stiff path when the smallest force-law exponent is below STIFF_BELOW
    (where the explicit check fails almost always, measured on the study), otherwise the
    explicit path; `simulate` hands an explicit run that fails its check after step halving
    to the stiff path. Without the accuracy check: the explicit path, once."""
    if settings.path != "auto":
        return settings.path, "asked for"
    if not settings.accuracy_check:
        return "explicit", "accuracy_check=False: one explicit run, unchecked"
    n_min = min(params[n] for _, n in POWER_LAWS)
    if n_min < STIFF_BELOW:
        return "stiff", f"smallest force-law exponent {n_min:g} < {STIFF_BELOW:g}"
    return "explicit", f"smallest force-law exponent {n_min:g} >= {STIFF_BELOW:g}"


class _Budget:
    """The step and wall-time budgets over all integrations of one `simulate` call."""

    def __init__(self, settings: Settings, stats: SolverStats):
        self.settings, self.stats, self.start = settings, stats, time.perf_counter()

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def check(self, n_steps: int, h: float) -> None:
        """SolveFailed when a run of n_steps would exceed a budget."""
        s = self.settings
        if self.stats.steps + n_steps > s.max_steps:
            raise SolveFailed(f"step budget exceeded: a run at h = {h:g} s needs {n_steps} "
                              f"steps, {s.max_steps - self.stats.steps} of max_steps = "
                              f"{s.max_steps} left")
        if self.stats.steps and self.elapsed() * (1 + n_steps / self.stats.steps) > s.max_wall_s:
            raise SolveFailed(f"wall-time budget exceeded: a run at h = {h:g} s would end "
                              f"after max_wall_s = {s.max_wall_s:g} s")

    def add(self, steps: int, evaluations: int, h: float) -> None:
        self.stats.steps += steps
        self.stats.function_evaluations += evaluations
        if self.elapsed() > self.settings.max_wall_s:
            raise SolveFailed(f"wall-time budget exceeded: {self.settings.max_wall_s:g} s "
                              f"at h = {h:g} s")


def simulate(params: ParameterSet, settings: Settings | None = None) -> Response:
    """Simulate the multibody model; see `Settings` and the module doc for the paths."""
    settings = settings or Settings()
    stats = SolverStats()
    budget = _Budget(settings, stats)
    road = settings.road.road(params)
    try:
        Drive.of(params, settings.rear_road, road).check_covers(settings.grid.t_end)
    except ValueError as exc:
        return failed(MODEL, KINEMATICS, params, settings.solver_record(), str(exc), stats)
    # the largest step any path takes: the explicit check's 2h, the stiff path's first step
    window = window_size(road, params.v_ms, max(2.0 * settings.step_size, settings.stiff_step))

    def system(core: bool) -> Truck:
        """The system for this run; core: with the linear core on the laws whose exponent is
        below 1 (the only ones it changes, `truck.core_values`)."""
        cores = tuple(exponents_below_one(params)) if core else ()
        found = truck(settings.user_functions, settings.gravity, settings.rear_road, cores,
                      window)
        found.set_parameters(params, settings.gravity, settings.rear_road,
                             road if window else None)
        if core:
            found.set_linear_core(settings.linear_core)
        return found

    path, why = choose_path(params, settings)
    if path == "explicit":
        response, refused, finest = _explicit(params, settings, system(settings.linear_core > 0),
                                              budget, why)
        if not (settings.path == "auto" and refused):
            return response
        # Refused by its check after step halving (the error does not fall fast enough, or
        # every step tried was unstable): the stiff path, which records this attempt.
        explicit = {k: response.solver[k] for k in ("accuracy", "steps_tried")}
        core = bool(exponents_below_one(params)) or settings.linear_core > 0
        return _stiff(params, settings, system(core), budget,
                      f"the explicit path failed its check: {response.reason}",
                      {**explicit, "reason": response.reason}, finest)
    return _stiff(params, settings, system(True), budget, why, None, None)


def _explicit(params, settings, system, budget, why):
    """The explicit path: (response, refused, finest). refused: failed by the accuracy check
    after at least one step halving (not by a budget or by a solver error); finest: then
    (h, run, RMS estimates of every comparison) of its finest stable run, else None."""
    solver = {**settings.solver_record(), "path": "explicit", "path_reason": why}
    grid = settings.grid
    estimates = []

    def fail(reason: str, refused: bool = False):
        budget.stats.wall_s = budget.elapsed()
        finest = (h, fine, estimates) if refused and fine is not None else None
        return failed(MODEL, KINEMATICS, params, solver, reason, budget.stats), refused, finest

    def run(h: float):
        """One integration at step h within the budgets: (time, states, acc, rms)."""
        n_steps = int(round(grid.t_end / h))
        budget.check(n_steps, h)
        t, Y, acc, steps, evaluations, wall = system.run(settings.method, h, grid.t_end, grid.dt,
                                                         settings.end_of_step_accelerations)
        budget.add(steps, evaluations, h)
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
    h, fine = settings.step_size, None
    try:
        fine = attempt(h)
        if not settings.accuracy_check and fine is None:
            raise SolveFailed(diverged[h])
        if settings.accuracy_check:
            h, fine, converged = _halving_check(attempt, h, fine, settings, solver, estimates,
                                                diverged)
            solver["steps_tried"] = tried
            if not converged:
                return fail(_refusal(solver["accuracy"], len(tried) - 2, h, settings),
                            len(tried) > 2)
        solver["steps_tried"] = tried
        solver["step_size"] = h
    except SolveFailed as exc:
        solver["steps_tried"] = tried
        return fail(str(exc))

    t, Y, acc, value = fine
    estimate = solver["accuracy"]["rms_estimate_rel"] if settings.accuracy_check else None
    budget.stats.wall_s = budget.elapsed()
    return Response(model=MODEL, kinematics=KINEMATICS, params=params, solver=solver,
                    status="ok", time=t, body_acceleration=acc, states=Y, rms=value,
                    metrics=metrics_of(t, acc, settings.rms_t_start), stats=budget.stats,
                    error_estimate=estimate), False, None


def _halving_check(attempt, h, fine, settings, solver, estimates, diverged):
    """The explicit accuracy check (module doc) from the run `fine` at h: (h, run, passed) of
    the last comparison. `attempt(h)` integrates at h (None where unstable, the reason in
    `diverged`); the comparison's record goes to solver["accuracy"], each relative RMS
    estimate to `estimates`."""
    coarse = attempt(2.0 * h)
    previous = None  # normalised estimate of the previous level
    previous_change = 0.0  # its RMS change (absolute)
    converged = False
    for refinement in range(settings.max_refinements + 1):
        if fine is None or coarse is None:
            # Unstable at h or 2h: not accurate, no rate to judge by; halve.
            converged, previous, previous_change = False, None, 0.0
            solver["accuracy"] = {"step_size": h, "compared_with": 2.0 * h, "passed": False,
                                  "diverged": diverged.get(h) or diverged[2.0 * h]}
            if refinement == settings.max_refinements:
                break
            h /= 2.0
            coarse, fine = fine, attempt(h)
            continue
        change = rms_change(fine, coarse, settings.rms_t_start)
        # at least the previous comparison's change / HALVING_FALL (a faster fall is luck)
        rms_estimate = max(change, previous_change / HALVING_FALL)
        previous_change = change
        series_estimate = float(np.max(np.abs(fine[2] - coarse[2])))
        # > 1 means not accurate enough: how far from the tolerances we are
        norm = max(rms_estimate / (settings.accuracy * fine[3] + settings.atol),
                   series_estimate / settings.series_atol)
        converged = bool(norm <= 1.0)
        estimates.append(float(rms_estimate / fine[3]) if fine[3] > 0 else 0.0)
        solver["accuracy"] = {
            "step_size": h, "compared_with": 2.0 * h,
            "rms_change": float(change), "rms_estimate": float(rms_estimate),
            "rms_estimate_rel": float(rms_estimate / fine[3]) if fine[3] > 0 else 0.0,
            "series_estimate": series_estimate, "passed": converged}
        if converged or refinement == settings.max_refinements:
            break
        if previous is not None:
            # Hopeless at the observed rate even with every halving left (with a margin of
            # 10: the estimates are noisy near the tolerance): stop now.
            rate = norm / previous
            left = settings.max_refinements - refinement
            if norm * rate ** left > 10.0:
                solver["accuracy"]["halving_rate"] = rate
                break
        previous = norm
        h /= 2.0
        coarse, fine = fine, attempt(h)
    return h, fine, converged


def _refusal(a: dict, halvings: int, h: float, settings: Settings) -> str:
    """The reason of a run the explicit check refuses (`a`: its last comparison)."""
    if "diverged" in a:
        return (f"unstable at the smallest step tried (after {halvings} step halvings, "
                f"max_refinements = {settings.max_refinements}): {a['diverged']}")
    return (f"accuracy check failed after {halvings} step halvings (max_refinements = "
            f"{settings.max_refinements}): at h = {h:g} s the RMS changes by "
            f"{a['rms_estimate_rel']:.3g} (relative; accuracy = {settings.accuracy:g}) and the "
            f"acceleration series by up to {a['series_estimate']:.3g} m/s^2 (series_atol = "
            f"{settings.series_atol:g}) against h = {2 * h:g} s"
            + (f"; stopped early, the estimate changes by a factor {a['halving_rate']:.2g} per "
               "halving, too slow for the halvings left" if "halving_rate" in a else ""))


def _stiff(params, settings, system, budget, why, explicit_attempt, finest) -> Response:
    """The stiff path: a DELTA continuation, then step halving at the last DELTA.

    Integrator, from the exponents: where a damper law has an exponent below 1 its core is a
    damper of slope up to c * DELTA**(d - 1) (1e10 N s/m at d_rs = 0.11, DELTA = 1e-6), far
    beyond any explicit step (h < 2.8 m / slope), so Exudyn's implicit trapezoidal rule with
    Newton (`Truck.run_implicit`) at `stiff_step`. Otherwise the cores are stiff springs
    whose oscillation (omega = sqrt(slope / mass), `truck.core_frequency`) the solution
    really contains and the integrator must resolve: the implicit trapezoidal rule at steps
    that do not was off by up to 15 % (s_rs = 0.145, against Radau at rtol 1e-10), RK44
    converges there, so RK44 at the largest step stiff_step / 2**k with omega * h <=
    CORE_STEP_PHASE. The same rule bounds the implicit step where spring cores exist too.

    Continuation (linear_core = 0 and an exponent below 1): DELTA = DELTAS[...][0], [1], ...
    each a full run at its first step, until two consecutive RMS differ by at most `accuracy`
    (relative) and less than the difference before (`_delta_error`); a level that fails
    (e.g. Newton at its minimum step) or would not fit the budgets together with its step
    check ends the sequence at the level before; on spring cores so does a level whose DELTA
    error is small against its step error (SETTLED: its step check then runs after it, before
    the next level). Fixed DELTA (linear_core > 0), or no
    exponent below 1: one level, no DELTA error; for a run the explicit check refused
    (`finest`) that level is the explicit path's finest run, and the step check goes on
    halving from there (its estimates continue the explicit check's).

    Step check at the last DELTA (`_step_check`): against 2h, then halving the step (up to
    `stiff_refinements` times) until the RMS change against the step before (`rms_change`,
    relative) is within max(accuracy, DELTA error): a step error below the DELTA error buys
    nothing; series outside the asymptotic range make their spread the step error. RK44 on
    spring cores: the one comparison against 2h, the step error the larger of RMS change and
    series spread (`_step_error`: halving does not converge there). The
    continuation's differences come from runs at the same step (their step errors cancel;
    measured at d_rs = 0.11 on a 5 s record: the step error at 1 ms and at 0.5 ms was the
    same to 1e-6 for DELTA from 1e-5 to 1e-7).

    Result: the RMS at the last DELTA and the finest step, with error_estimate = DELTA error
    + step error (`_sequence_error` for both). A run that meets `accuracy` nowhere but
    bounds both errors is ok with that larger estimate; one that cannot bound them (fewer
    than three DELTA levels, no step halving, or growing differences) is failed with the
    reason.
    """
    grid = settings.grid
    trapezoidal = bool(exponents_below_one(params, DAMPER_LAWS))
    method = "trapezoidal" if trapezoidal else "RK44"
    if settings.linear_core > 0:
        deltas, continuation = (settings.linear_core,), "fixed DELTA (linear_core)"
    elif exponents_below_one(params):
        deltas, continuation = DELTAS["trapezoidal" if trapezoidal else "RK44"], "DELTA -> 0"
    else:
        deltas, continuation = (0.0,), "none (no force-law exponent below 1)"
    solver = {**settings.solver_record(), "path": "stiff", "path_reason": why,
              "solver": "MainSolverImplicitSecondOrder" if trapezoidal else "MainSolverExplicit",
              "method": method, "continuation": continuation,
              "cores": exponents_below_one(params)}
    if trapezoidal:
        solver.update(spectral_radius=1.0, newton="modified, numerical Jacobian",
                      adaptive_step="halved where Newton fails; each output interval "
                                    "solved to its end")
    if explicit_attempt is not None:
        solver["explicit_attempt"] = explicit_attempt

    def first_step(delta: float) -> float:
        """stiff_step, halved until omega_core * h <= CORE_STEP_PHASE."""
        h, omega = settings.stiff_step, core_frequency(params, delta)
        while omega * h > CORE_STEP_PHASE:
            h /= 2.0
        return h

    def n_steps(h: float) -> int:
        return int(round(grid.t_end / h))

    def solve(delta: float, h: float):
        """(time, states, acc, rms) at one DELTA and step, within the budgets."""
        budget.check(n_steps(h), h)
        system.set_linear_core(delta)
        if trapezoidal:
            t, Y, acc, steps, evaluations, _ = system.run_implicit(h, grid.t_end, grid.dt, delta)
        else:
            t, Y, acc, steps, evaluations, _ = system.run(method, h, grid.t_end, grid.dt,
                                                          settings.end_of_step_accelerations)
        budget.add(steps, evaluations, h)
        return t, Y, acc, rms_of(t, acc, settings.rms_t_start)

    def fail(reason: str) -> Response:
        budget.stats.wall_s = budget.elapsed()
        return failed(MODEL, KINEMATICS, params, solver, reason, budget.stats)

    levels, runs, prior = [], [], []
    if finest is not None and deltas == (0.0,):
        h, run, prior = finest
        runs.append(run)
        levels.append({"delta": 0.0, "step_size": h, "rms": run[3], "steps": n_steps(h),
                       "from": "the explicit path's finest run"})
        deltas = ()
    spring_cores = not trapezoidal and bool(exponents_below_one(params, SPRING_LAWS))
    checked = {}  # spring cores: level index -> its step check (_step_check's result)

    def check_level(i: int):
        if i not in checked:  # against 2h only on spring cores: the target does not matter
            checked[i] = _step_check(solve, levels[i]["delta"], levels[i]["step_size"], runs[i],
                                     not prior, settings.accuracy, 0, budget,
                                     settings.rms_t_start)
            levels[i]["step_check"] = checked[i][2]
        return checked[i]

    def settled(values: list[float]) -> bool:
        """Spring cores: the DELTA error is below 1/SETTLED of this level's step error, which
        is beyond the accuracy (module constant SETTLED)."""
        delta_error, _ = _delta_error(values, settings.accuracy, True, True)
        if delta_error is None:
            return False
        checks = check_level(len(values) - 1)[2]
        step_error = _step_error(prior, checks, settings.accuracy, True)[0] if checks else None
        if step_error is None or step_error <= settings.accuracy \
                or SETTLED * delta_error > step_error:
            return False
        solver["settled"] = (f"DELTA error {delta_error:.2g} <= step error {step_error:.2g} / "
                             f"{SETTLED:g} at DELTA {levels[-1]['delta']:g}, h = "
                             f"{levels[-1]['step_size']:g} s (beyond accuracy "
                             f"{settings.accuracy:g}): no further level")
        return True

    stop = _continuation(deltas, first_step, solve, n_steps, budget, settings.accuracy,
                         levels, runs, _not_falling if spring_cores else _wandering,
                         # the level + its check: against 2h only on spring cores, else
                         # against 2h and one halving at least
                         1.5 if spring_cores else 3.5,
                         settled if spring_cores and continuation == "DELTA -> 0" else None)
    solver["levels"] = levels
    solver["stopped_by"] = stop
    if not levels:
        return fail(f"stiff path: no level solved; {stop}")
    delta_error, verdict = _delta_error([level["rms"] for level in levels], settings.accuracy,
                                        continuation == "DELTA -> 0", spring_cores)
    solver["delta_verdict"] = verdict
    if delta_error is None:
        return fail(f"stiff path: {verdict}" + (f"; stopped by {stop}" if stop else ""))

    # Step check at the last DELTA (on spring cores perhaps done by `settled` already).
    delta, target = levels[-1]["delta"], max(settings.accuracy, delta_error)
    if spring_cores:
        h, final, checks, step_stop = check_level(len(levels) - 1)
    else:
        h, final, checks, step_stop = _step_check(
            solve, delta, levels[-1]["step_size"], runs[-1], not prior, target,
            settings.stiff_refinements, budget, settings.rms_t_start)
    solver["step_check"] = checks
    solver["step_check_stopped_by"] = step_stop
    step_error, step_verdict = _step_error(prior, checks, target, spring_cores)
    solver["step_verdict"] = step_verdict
    if step_error is None:
        solver["accuracy"] = {"passed": False, "step_check": checks}
        return fail(f"stiff path: accuracy check failed at DELTA {delta:g}: the step error "
                    f"is not bounded ({step_verdict}; stiff_refinements = "
                    f"{settings.stiff_refinements})"
                    + (f"; stopped by {step_stop}" if step_stop else ""))
    error = delta_error + step_error
    solver.update(step_size=h, linear_core=delta, error_estimate=error,
                  error_parts={"delta": delta_error, "step": step_error},
                  accuracy={"passed": error <= settings.accuracy, "error_estimate": error})
    t, Y, acc, value = final
    budget.stats.wall_s = budget.elapsed()
    return Response(model=MODEL, kinematics=KINEMATICS, params=params, solver=solver,
                    status="ok", time=t, body_acceleration=acc, states=Y, rms=value,
                    metrics=metrics_of(t, acc, settings.rms_t_start), stats=budget.stats,
                    error_estimate=error)


def _continuation(deltas, first_step, solve, n_steps, budget, accuracy, levels, runs,
                  unsettled, room, settled=None) -> str:
    """Solve DELTA = deltas[0], [1], ... (each at `first_step(delta)`), appending each level's
    record to `levels` and its run to `runs`, until the RMS values converge (`_converged`), are
    `unsettled` (`_wandering`, on spring cores `_not_falling`: more levels cost more and
    their bar is the range of the levels, `_delta_error`) or, from the third level on,
    `settled(values)` (spring cores: see SETTLED). A level that fails or
    would not fit the budgets with a step check after it (`room` times its steps) ends the
    sequence: returns why
    ("" when it ended otherwise)."""
    for delta in deltas:
        h = first_step(delta)
        began = budget.elapsed()
        try:
            if levels:  # room for this level and a step check after it?
                budget.check(int(room * n_steps(h)), h)
            run = solve(delta, h)
        except SolveFailed as exc:  # includes Diverged
            return f"DELTA {delta:g}, h = {h:g} s: {exc}"
        runs.append(run)
        levels.append({"delta": delta, "step_size": h, "rms": run[3], "steps": n_steps(h),
                       "wall_s": round(budget.elapsed() - began, 3)})
        values = [level["rms"] for level in levels]
        if _converged(values, accuracy) or unsettled(values) \
                or (settled is not None and len(values) >= 3 and settled(values)):
            break
    return ""


def _step_check(solve, delta, h, run, against_coarser, target, halvings, budget, t_start):
    """Step check at the last DELTA: (h, run, checks, stopped by) of the finest run.

    First the run at h against one at 2h (half its cost; skipped after a refused explicit
    path, whose comparisons continue here: `against_coarser` False), then halving (up to
    `halvings` times: stiff_refinements, 0 for RK44 on spring cores, `_step_error`) while the
    RMS estimate (`rms_change`, relative; at least the
    previous one / HALVING_FALL, as the explicit check) is beyond `target`. Stops at once when
    the series are outside the asymptotic range (`series_spread_rel` > NON_ASYMPTOTIC:
    halving does not bring them back within the cost of a run, measured at s_rs = 0.0725).
    """
    checks, stop, previous = [], "", 0.0
    pairs = [(2.0 * h, "coarse")] if against_coarser else []
    pairs += [(h / 2.0 ** k, "fine") for k in range(1, halvings + 1)]
    fine = run
    for step, kind in pairs:
        began = budget.elapsed()
        try:
            other = solve(delta, step)
        except SolveFailed as exc:
            stop = f"h = {step:g} s: {exc}"
            if kind == "coarse":
                continue  # no coarser comparison: check by halving
            break
        coarse, fine = (other, fine) if kind == "coarse" else (fine, other)
        if kind == "fine":
            h = step
        rms = fine[3]
        change = rms_change(fine, coarse, t_start) / rms if rms > 0 else 0.0
        estimate = max(change, previous / HALVING_FALL)
        previous = change
        keep = fine[0] >= t_start - T_START_SLACK
        difference = fine[2][keep] - coarse[2][keep]
        spread = float(np.sqrt(np.mean(difference ** 2)) / rms) if rms > 0 else 0.0
        checks.append({"step_size": h, "compared_with": 2.0 * h, "rms": rms,
                       "wall_s": round(budget.elapsed() - began, 3),
                       "rms_change_rel": float(change), "rms_estimate_rel": float(estimate),
                       "series_estimate": float(np.max(np.abs(fine[2] - coarse[2]))),
                       "series_spread_rel": spread})
        if estimate <= target or spread > NON_ASYMPTOTIC:
            break
    return h, fine, checks, stop


def _step_error(prior: list[float], checks: list[dict], target: float,
                spring_cores: bool) -> tuple[float | None, str]:
    """(step error, verdict) of the step check.

    RK44 on spring cores: the larger of the RMS change against 2h and the series spread
    (RMS of the difference / RMS, which bounds the RMS change): there the RMS change
    understates the error (s_ft = 0.055, DELTA 1e-5, 62.5 us against 125 us: change 5.6e-5,
    spread 1.0e-3, the difference from the analytic model 2.3e-4) and halving does not
    converge (s_fs = 0.13: change 1.4e-5, then 1.3e-4; spread 4.8e-4, then 1.1e-3).
    Otherwise `_sequence_error` of the estimates (after the explicit path's, `prior`), or
    the spread where it exceeds NON_ASYMPTOTIC and that."""
    estimates = prior + [c["rms_estimate_rel"] for c in checks]
    spread = checks[-1]["series_spread_rel"] if checks else 0.0
    if spring_cores and checks:
        error = max(estimates[-1], spread)
        return error, (f"RK44 on spring cores: the larger of the RMS change "
                       f"{estimates[-1]:.2g} and the series spread {spread:.2g} against 2h")
    error, verdict = _sequence_error(estimates, target)
    if error is not None and spread > NON_ASYMPTOTIC and spread > error:
        error = spread
        verdict += (f"; the acceleration series differ by {spread:.2g} of the RMS between the "
                    f"last two steps (beyond {NON_ASYMPTOTIC:g}: outside the asymptotic range), "
                    "the error bar")
    return error, verdict


def _differences(values: list[float]) -> list[float]:
    """Relative change from each RMS to the next (relative to the later one)."""
    return [abs(b - a) / abs(b) if b else abs(b - a) for a, b in zip(values, values[1:])]


def _converged(values: list[float], accuracy: float) -> bool:
    """Three levels at least, the last difference within accuracy and below the one before."""
    d = _differences(values)
    return len(d) >= 2 and d[-1] <= accuracy and d[-1] < d[-2]


def _not_falling(values: list[float]) -> bool:
    """At least two differences, the last no smaller than the one before."""
    d = _differences(values)
    return len(d) >= 2 and d[-1] >= d[-2]


def _wandering(values: list[float]) -> bool:
    """The differences rise again without exceeding an earlier one (`_sequence_error`)."""
    d = _differences(values)
    return len(d) >= 3 and d[-1] >= d[-2] and d[-1] <= max(d[:-2])


def _delta_error(values: list[float], accuracy: float, continued: bool,
                 spring_cores: bool = False) -> tuple[float | None, str]:
    """(DELTA error, verdict) of the continuation's RMS values; None = no bound (failed).

    RK44 on spring cores: any sequence that stops falling gets the range as well, since its
    levels run at different steps (each resolves its own core) and their differences carry
    RK44's step error: at s_ft = 0.11 the levels 1e-3, 1e-4, 1e-5 differ by 6.1e-5, 1.2e-4
    while the run at 1e-4 (1e-5) is 9.6e-5 (8.4e-5) off the analytic model at the same
    DELTA, whose own RMS changes by 1.1e-4 from 1e-4 to 1e-5: step noise, not divergence.

    Wandering values (`_wandering`): the range of all of them. At s_rs = 0.0725 the levels
    DELTA 1e-3 .. 1e-6 gave 0.8087, 0.7906, 0.7928, 0.7871 (differences 2.3e-2, 2.8e-3,
    7.2e-3) and the last one was 5.0e-2 off the analytic model at DELTA 1e-6: the larger of
    the last two differences (7.2e-3) plus the step error (1.3e-3 from the RMS change) would
    not have covered it; the range (2.7e-2) plus the spring-core step error (the series
    spread, 2.9e-2) does, with little margin: an error bar, not a digit."""
    if not continued:
        return 0.0, "one level (no DELTA continuation)"
    if len(values) < 3:
        return None, (f"DELTA continuation without a bound: {len(values)} level(s) solved, "
                      "three at least are needed")
    if _wandering(values) or (spring_cores and _not_falling(values)):
        # An ill-conditioned limit (s_rs = 0.0725), or step noise (spring cores): the bar is
        # everything the continuation saw, not the last differences.
        error = (max(values) - min(values)) / abs(values[-1])
        shown = ", ".join(f"{x:.2g}" for x in _differences(values))
        why = ("wandering, an ill-conditioned limit" if _wandering(values) else
               "not falling; spring-core levels run at different steps, their differences "
               "carry RK44's step error")
        return error, (f"DELTA continuation: differences {shown}, {why}: error bar "
                       f"{error:.2g}, the range of all levels' RMS")
    error, verdict = _sequence_error(_differences(values), accuracy, at_least=2)
    return error, f"DELTA continuation: {verdict}"


def _sequence_error(d: list[float], target: float,
                    at_least: int = 1) -> tuple[float | None, str]:
    """(error of the last value, verdict) from the differences d between consecutive values
    of a sequence that should converge (DELTA -> 0, or step halving); None = no bound.

    Fewer than `at_least` differences: no bound. Within target (falling if more than one):
    the last difference, undivided (a guide: the last value's error is the tail of the
    differences still to come); a single one beyond target too (the undivided halving
    estimate the explicit check uses). Beyond target, falling (ratio r = d[-1]/d[-2]
    below 1): the geometric tail d[-1] * r / (1 - r), and at least d[-1] (measured: RMS(DELTA)
    falls by about 10 per decade at d_rs = 0.11, the step error by about 2.8 per halving).
    Not falling, but no larger than the largest one before (a wandering sequence, e.g. a
    tolerance-sensitive response): the larger of the last two (the DELTA continuation takes
    the range of its levels instead, `_delta_error`). A growing one: no bound."""
    if len(d) >= max(1, at_least) and d[-1] <= target and (len(d) == 1 or d[-1] < d[-2]):
        return d[-1], f"last difference {d[-1]:.2g} <= {target:.2g}"
    if not d or len(d) < at_least:
        return None, f"no bound from {len(d)} difference(s), {at_least} at least are needed"
    if len(d) == 1:  # the step-halving estimate of the explicit check, beyond target here
        return d[0], f"one difference {d[0]:.2g}, beyond {target:.2g} (the halving estimate)"
    shown = ", ".join(f"{x:.2g}" for x in d)
    ratio = d[-1] / d[-2] if d[-2] > 0 else math.inf
    if ratio < 1.0:
        error = d[-1] * max(1.0, ratio / (1.0 - ratio))
        return error, (f"beyond {target:.2g} but falling (differences {shown}): error "
                       f"{error:.2g} (geometric tail)")
    if d[-1] <= max(d[:-2], default=0.0):
        error = max(d[-2], d[-1])
        return error, (f"beyond {target:.2g}, wandering (differences {shown}): error {error:.2g} "
                       "(the larger of the last two)")
    return None, f"not converging (differences {shown})"
