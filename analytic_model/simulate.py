"""Simulation of the reference ODE: the explicit path, the stiff path and the choice between them.

explicit  compiled DOP853 (`fast`) or any scipy method (backend "scipy"), on
          the spec's model as written; the error estimate is a measured multiple
          of rtol.
stiff     compiled Radau IIA 5 (`stiff`) on the model with a linear core of width
          DELTA (see `equations`), continued in DELTA towards 0: the spec's model
          is the limit, and the run returns the last RMS with an error estimate
          from the continuation (`_limit`).

Which path runs is decided from the force-law exponents (`choose_path`: the
stiff path below STIFF_BELOW) and, in auto mode, from the explicit path's step
rate (a run that crawls past its pro-rata budget goes to the stiff path), never
from which parameter is being varied; it is recorded in `Response.solver`.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy.integrate import DOP853, LSODA, RK23, RK45, BDF, Radau

from firetruck_core import (AccuracyCheck, Drive, ParameterSet, Response, Scenario, SolverStats,
                            failed)
from firetruck_core.constants import MAX_STEPS_LIMIT
from firetruck_core.metrics import response_metrics, rms_of
from firetruck_core.parameters import EXPONENT_NAMES
from firetruck_core.road import ProfileRoad, SineRoad

from . import equations, fast, stiff

METHODS = {"DOP853": DOP853, "RK45": RK45, "RK23": RK23, "Radau": Radau, "BDF": BDF,
           "LSODA": LSODA}
BACKENDS = ("numba", "scipy")  # numba: the compiled DOP853 of fast.py; scipy: any METHODS
PATHS = ("auto", "explicit", "stiff")
ACCURACY_RANGE = (1e-8, 0.1)  # relative RMS error; the stiff path's rtol is 1e-4 of it

# Measured choices of the paths (the figures: README, low-exponent region).
STIFF_BELOW = 0.5  # auto: the stiff path when the smallest exponent is below this
DELTAS = tuple(10.0 ** -k for k in range(3, 11))  # the continuation: 1e-3 m (m/s) down to 1e-10
# The explicit path's rtol from the accuracy: accuracy / 300 within [1e-9, 3e-8] (1e-9 at
# simulate's default accuracy 1e-7, 3e-8 at the study's 1e-5). Measured over the 4394
# explicit runs of the default study against the same runs at rtol 1e-9: at 3e-8 every run
# within 3e-6 (exponents >= 1) and 5.5e-6 (an exponent in [0.5, 1)) but one (d_rs = 165 %,
# 2e-5: a point whose RMS moves by that much with round-off-level changes of the
# equations; 6e-6 against rtol 1e-12 of the same code); at 1e-7 up to 1.3e-5 (m = 4 %,
# c_rs = 18 %), so not looser.
RTOL_PER_ACCURACY = 1 / 300
RTOL_FROM_ACCURACY = (1e-9, 3e-8)
# The explicit path's error estimate: the worst relative RMS error measured (against
# DOP853 at rtol 1e-12 on 337 study points: the 23 parameters at 15 levels from 1 to 200 %
# and 16 points with exponents from 0.506 to 0.88; at 3e-8 and 1e-7 also over the whole
# study, above), with margin, at the tabled rtol at or above the run's: (rtol, every
# exponent >= 1, an exponent in [0.5, 1)); measured worst: 2.2e-7 / 6.3e-6 at rtol 1e-9,
# 9.5e-7 / 8.2e-6 at 1e-8, 3e-6 / 5.5e-6 at 3e-8, 1.3e-5 / 1.6e-5 at 1e-7, 2.2e-4 /
# 1.6e-5 at 1e-6. Not proportional to rtol: it does not shrink below 1e-9, and with an
# exponent below 1 (the law's slope is infinite at zero) it stays near 1e-5 at any rtol.
# Beyond 1e-6: proportional (unmeasured).
EXPLICIT_ERRORS = ((1e-9, 3e-7, 1.2e-5), (1e-8, 1.5e-6, 1.2e-5), (3e-8, 4e-6, 1.2e-5),
                   (1e-7, 2e-5, 2e-5), (1e-6, 3e-4, 3e-4))


def explicit_rtol(accuracy: float) -> float:
    """The explicit path's rtol when none is given (see RTOL_PER_ACCURACY)."""
    low, high = RTOL_FROM_ACCURACY
    return min(high, max(low, RTOL_PER_ACCURACY * accuracy))


def explicit_error_estimate(rtol: float, below_1: bool) -> float:
    """The explicit path's error estimate at `rtol` (EXPLICIT_ERRORS)."""
    for tabled, worst, worst_below_1 in EXPLICIT_ERRORS:
        if rtol <= tabled * (1 + 1e-9):
            return worst_below_1 if below_1 else worst
    tabled, worst, worst_below_1 = EXPLICIT_ERRORS[-1]
    return (worst_below_1 if below_1 else worst) * rtol / tabled


@dataclass(frozen=True)
class Settings(Scenario):
    """How the reference ODE is solved, on top of what is simulated (`Scenario`).

    Parameters
    ----------
    gravity, rear_road, grid, rms_t_start, linear_core, road
        What is simulated: see `firetruck_core.Scenario` (`linear_core` is the
        regularisation of exponents below 1 described in `equations`). A `linear_core`
        > 0 fixes DELTA (no continuation) on either path.
    kinematics : str
        "small-angle" (the paper's, the default) or "exact".
    method : str
        For backend "scipy": one of METHODS (scipy's OdeSolver classes); backend
        "numba" is "DOP853" only.
    backend : str
        The explicit path's integrator: "numba" (compiled DOP853 of `fast`, the
        default) or "scipy".
    rtol : float or None
        The explicit path's relative tolerance; None: from the accuracy,
        `explicit_rtol` (1e-9 at the default accuracy 1e-7, 3e-8 at the study's 1e-5).
    atol : float
        The explicit path's absolute tolerance.
    max_steps : int
        Step budget that stops a run that crawls: per solve (pro rata of the simulated
        time) on the explicit path, for all DELTA levels together on the stiff path.
    max_wall_s : float
        Wall-time budget of a run (s).
    path : str
        "auto" (the default: `choose_path`), "explicit" or "stiff" (module docstring).
    accuracy : float
        The relative RMS error the run aims at, in ACCURACY_RANGE: the stiff path's
        stopping tolerance, which also sets its integrator tolerances
        (`stiff_tolerances`), and the explicit rtol when none is given.

    Raises
    ------
    ValueError
        An option outside its range or a combination that cannot run, naming it.

    Examples
    --------
    >>> from analytic_model import Settings
    >>> Settings(accuracy=1e-5).rtol
    3e-08
    >>> Settings(gravity=True, kinematics="exact").gravity
    True
    """

    kinematics: str = "small-angle"
    method: str = "DOP853"
    backend: str = "numba"
    rtol: float | None = None  # None: explicit_rtol(accuracy)
    atol: float = 1e-12
    max_steps: int = 2_000_000
    max_wall_s: float = 600.0
    path: str = "auto"
    accuracy: float = 1e-7

    def __post_init__(self):
        super().__post_init__()
        if self.kinematics not in equations.KINEMATICS:
            raise ValueError(f"kinematics {self.kinematics!r} is not one of "
                             f"{', '.join(equations.KINEMATICS)}")
        if self.method not in METHODS:
            raise ValueError(f"method {self.method!r} is not one of {', '.join(METHODS)}")
        if self.backend not in BACKENDS:
            raise ValueError(f"backend {self.backend!r} is not one of {', '.join(BACKENDS)}")
        if self.path not in PATHS:
            raise ValueError(f"path {self.path!r} is not one of {', '.join(PATHS)}")
        if self.path == "stiff" and self.backend != "numba":
            raise ValueError("path 'stiff' is the compiled Radau of analytic_model.stiff: "
                             "it needs backend 'numba'")
        if not (math.isfinite(self.accuracy) and ACCURACY_RANGE[0] <= self.accuracy <= ACCURACY_RANGE[1]):
            raise ValueError(f"accuracy = {self.accuracy!r} must be in "
                             f"[{ACCURACY_RANGE[0]:g}, {ACCURACY_RANGE[1]:g}] (relative RMS error)")
        if self.rtol is None:
            object.__setattr__(self, "rtol", explicit_rtol(self.accuracy))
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
        # the compiled solver counts steps in a 64-bit integer
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) \
                or not 1 <= self.max_steps <= MAX_STEPS_LIMIT:
            raise ValueError(f"max_steps = {self.max_steps!r} must be a whole number in [1, 1e12]")

    def solver_record(self) -> dict:
        """The solver part of a result's provenance."""
        library = "scipy" if self.backend == "scipy" else "analytic_model.fast (numba)"
        return {"library": library, "backend": self.backend, "method": self.method, "rtol": self.rtol, "atol": self.atol,
                "max_steps": self.max_steps, "max_wall_s": self.max_wall_s,
                "gravity": self.gravity, "rear_road": self.rear_road,
                "rms_t_start": self.rms_t_start, "linear_core": self.linear_core,
                **self.road.record(),
                "path": self.path, "accuracy": self.accuracy, "grid": asdict(self.grid)}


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


def smallest_exponent(params: ParameterSet) -> float:
    return min(params[n] for n in EXPONENT_NAMES)


def choose_path(params: ParameterSet, settings: Settings) -> tuple[str, str]:
    """The path a run takes, and why (recorded in the result)."""
    if settings.path != "auto":
        return settings.path, "asked for"
    if settings.backend == "scipy":
        return "explicit", "backend 'scipy' (the scipy method asked for)"
    n_min = smallest_exponent(params)
    if n_min < STIFF_BELOW:
        return "stiff", f"smallest force-law exponent {n_min:g} < {STIFF_BELOW:g}"
    return "explicit", f"smallest force-law exponent {n_min:g} >= {STIFF_BELOW:g}"


def stiff_tolerances(accuracy: float, delta: float) -> tuple[float, float]:
    """(rtol, atol) of the stiff path at core width `delta`.

    rtol = 1e-4 accuracy: the kinks at |x| = delta need it (measured: rtol 1e-8
    moved the RMS by 1e-5, 1e-9 by 3e-8, at d_rs = 0.11). atol = delta/100 at
    accuracies up to 3.3e-6: the core must be resolved (atol 1e-8 at delta 1e-8
    moved the RMS by 3e-5), while a smaller atol only resolves fast, tiny
    oscillations on stiff spring cores that carry no RMS (s_fs = 0.065: 9x the
    steps for 1.5e-6). Looser accuracies loosen it, 3000 accuracy delta, to
    delta/30 at most: at delta 1e-6 against delta/1000 (rtol 1e-10), on d_rs 5 %,
    d_fs 15 %, s_fs 10 and 35 %, s_rt 10 and 40 %, s_rs 30 %, s_ft 40 %, delta/30
    moved the RMS by at most 2.7e-6 (delta/100: 3.9e-6) in 1.3-2x fewer steps.
    """
    return 1e-4 * accuracy, delta * min(1 / 30, max(0.01, 3000.0 * accuracy))


def simulate(params: ParameterSet, settings: Settings | None = None) -> Response:
    """Simulate the reference ODE; see `Settings` for the options and the module for the paths."""
    settings = settings or Settings()
    road = settings.road.road(params)
    try:
        Drive.of(params, settings.rear_road, road).check_covers(settings.grid.t_end)
    except ValueError as exc:
        return failed("analytic", settings.kinematics, params, settings.solver_record(), str(exc),
                      accuracy=AccuracyCheck(asked=settings.accuracy))
    response = _solve(params, settings, road)
    if response.ok:  # from the run's final record (the stiff path's: its last DELTA)
        response.metrics = response_metrics(response, settings.rms_t_start)
    return response


def _solve(params: ParameterSet, settings: Settings, road: SineRoad | ProfileRoad) -> Response:
    """The run on the path `choose_path` picks (and the stiff path after a crawl)."""
    path, why = choose_path(params, settings)
    if path == "explicit":
        response = _explicit(params, settings, road, why)
        # The explicit path stops early (pro rata) when it crawls; in auto mode a
        # crawl caused by an exponent below 1 goes to the stiff path instead, with
        # what the attempt spent counted in the run's budgets.
        if (settings.path == "auto" and settings.backend == "numba" and not response.ok
                and response.reason.startswith("step budget") and smallest_exponent(params) < 1):
            return _stiff(params, settings, road,
                          f"the explicit path stopped ({response.reason})", spent=response.stats)
        return response
    return _stiff(params, settings, road, why)


def _explicit(params: ParameterSet, settings: Settings, road: SineRoad | ProfileRoad,
              why: str) -> Response:
    q = equations.pack(params, settings.kinematics, settings.gravity, settings.rear_road,
                       settings.linear_core, road)
    t_grid = settings.grid.times()
    if settings.backend == "numba":
        Y, stats, reason = fast.integrate_compiled(q, t_grid, settings.rtol, settings.atol,
                                                   settings.max_steps, settings.max_wall_s)
    else:
        Y, stats, reason = integrate_scipy(q, t_grid, settings)
    below_1 = smallest_exponent(params) < 1.0
    estimate = explicit_error_estimate(settings.rtol, below_1)
    solver = {**settings.solver_record(), "path": "explicit", "path_reason": why,
              "error_estimate": estimate,
              "error_estimate_basis": "the worst measured against DOP853 at rtol 1e-12 on study "
                                      f"points at this rtol, exponents "
                                      f"{'below 1' if below_1 else '>= 1'} (EXPLICIT_ERRORS)"}
    # No check on this path: its estimate is the worst error measured at its tolerance,
    # not a comparison with the accuracy, so it is not judged (reached None).
    unchecked = AccuracyCheck(asked=settings.accuracy)
    if reason:
        return failed("analytic", settings.kinematics, params, solver, reason, stats, unchecked)
    return _response(params, settings, q, t_grid, Y, stats, solver, estimate, unchecked)


def _response(params, settings, q, t_grid, Y, stats, solver, estimate,
              accuracy: AccuracyCheck) -> Response:
    acc = equations.body_acceleration_series(t_grid, Y, q)
    if not np.all(np.isfinite(acc)):
        return failed("analytic", settings.kinematics, params, solver,
                      "non-finite body acceleration", stats, accuracy)
    # the metrics follow in `simulate`, once the run's record is final
    return Response(model="analytic", kinematics=settings.kinematics, params=params,
                    solver=solver, status="ok", time=t_grid, body_acceleration=acc, states=Y,
                    rms=rms_of(t_grid, acc, settings.rms_t_start), stats=stats,
                    error_estimate=estimate, accuracy=accuracy)


def _stiff(params: ParameterSet, settings: Settings, road: SineRoad | ProfileRoad, why: str,
           spent: SolverStats | None = None) -> Response:
    """Radau at a sequence of rungs (DELTA, rtol, atol, `_rungs`), each one a full run; the
    last one is returned, with the continuation's error estimate (`_limit`).

    Continuation (linear_core = 0): DELTA = DELTAS[0], DELTAS[1], ... until two
    consecutive RMS differ by at most `accuracy` (relative), see `_limit`. Fixed
    DELTA (linear_core > 0): the run at rtol and a check at rtol/10. `spent`: what
    an explicit attempt before it used of the run's budgets.
    """
    t_grid = settings.grid.times()
    spent = spent or SolverStats()
    start = time.perf_counter() - spent.wall_s
    total = SolverStats(steps=spent.steps, function_evaluations=spent.function_evaluations)
    levels = []
    stop = ""
    last = None
    for delta, level_rtol, level_atol in _rungs(settings):
        q = equations.pack(params, settings.kinematics, settings.gravity, settings.rear_road,
                           delta, road)
        # max_steps and max_wall_s are the run's budgets: each level gets what is left
        wall_left = settings.max_wall_s - (time.perf_counter() - start)
        steps_left = settings.max_steps - total.steps
        stop = _not_started(levels, delta, steps_left, wall_left, t_grid[-1])
        if stop:
            break
        Y, stats, counts, reason = stiff.integrate(stiff.TRUCK, q, t_grid, np.zeros(8), level_rtol,
                                                   level_atol, steps_left, wall_left)
        total.steps += stats.steps
        total.function_evaluations += stats.function_evaluations
        if not reason:
            # one rung's run; its check is the continuation's, `_stiff_result`
            response = _response(params, settings, q, t_grid, Y, stats, {}, None,
                                 AccuracyCheck(asked=settings.accuracy))
            reason = response.reason
        if reason:
            stop = f"{reason} (at DELTA {delta:g} m, rtol {level_rtol:g})"
            break
        last = response
        levels.append({"delta": delta, "rtol": level_rtol, "atol": level_atol, "rms": last.rms,
                       "steps": stats.steps, "wall_s": round(stats.wall_s, 4), **counts})
        if settings.linear_core == 0 and _converged(levels, settings.accuracy):
            break
    total.wall_s = time.perf_counter() - start
    return _stiff_result(params, settings, why, levels, stop, last, total)


def _rungs(settings: Settings) -> list[tuple[float, float, float]]:
    """(DELTA, rtol, atol) of each run of the stiff path: the continuation over DELTAS, or
    at a fixed `linear_core` the run and its check at a tenth of the tolerances."""
    if settings.linear_core > 0:
        rtol, atol = stiff_tolerances(settings.accuracy, settings.linear_core)
        return [(settings.linear_core, rtol, atol), (settings.linear_core, rtol / 10, atol / 10)]
    return [(delta, *stiff_tolerances(settings.accuracy, delta)) for delta in DELTAS]


def _not_started(levels: list[dict], delta: float, steps_left: int, wall_left: float,
                 t_end: float) -> str:
    """Why the level at `delta` is not started, "" to start it.

    A level costs more steps than the one before (by the last ratio, measured up to about
    4 on spring cores): one that cannot fit in what is left is not started, neither in all
    nor in its first chunk, which the pro-rata budget allows only its share of (spring
    cores spend most of their steps in the start-up: one started regardless was stopped
    there, after 0.1-0.2 of the budget, for nothing).
    """
    if len(levels) >= 2:
        ratio = max(1.0, levels[-1]["steps"] / levels[-2]["steps"])
        expected = levels[-1]["steps"] * ratio
        expected_first = levels[-1]["first_chunk_steps"] * ratio
        allowed_first = steps_left * (levels[-1]["chunk_s"] / t_end + stiff.STARTUP_GRACE)
        if expected > steps_left or wall_left < levels[-1]["wall_s"] * ratio:
            return (f"DELTA {delta:g} m not tried: it would need about {expected:.3g} steps, "
                    f"{steps_left} of the run's budget left")
        if expected_first > allowed_first:
            return (f"DELTA {delta:g} m not tried: its first {levels[-1]['chunk_s']:g} s "
                    f"would need about {expected_first:.3g} steps, the pro-rata budget "
                    f"allows {allowed_first:.3g}")
    if wall_left <= 0 or steps_left <= 0:
        return f"DELTA {delta:g} m not tried: the run's step or wall-time budget is used up"
    return ""


def _stiff_result(params, settings, why, levels, stop, last, total) -> Response:
    """The stiff path's Response from its solved `levels` (`last`: the last one's Response,
    `stop`: why the sequence ended early, "" if it did not): ok with the continuation's
    error estimate, or failed with its verdict."""
    estimate, verdict = _limit(levels, settings.accuracy, fixed=settings.linear_core > 0)
    solver = {**settings.solver_record(), "path": "stiff", "path_reason": why,
              "library": "analytic_model.stiff (numba)", "method": "Radau IIA 5",
              "rtol": levels[-1]["rtol"] if levels else None,
              "atol": levels[-1]["atol"] if levels else None,
              "linear_core": levels[-1]["delta"] if levels else None,
              "continuation": "fixed DELTA, tolerance check" if settings.linear_core > 0
              else "DELTA -> 0", "levels": levels, "stopped_by": stop, "verdict": verdict,
              "error_estimate": estimate}
    if estimate is None:
        return failed("analytic", settings.kinematics, params, solver,
                      f"{stop}; {verdict}" if stop else verdict, total,
                      AccuracyCheck(asked=settings.accuracy))
    # the check: the continuation's (or the tolerance check's) estimate against the accuracy
    check = AccuracyCheck(asked=settings.accuracy, reached=bool(estimate <= settings.accuracy),
                          estimate=estimate)
    return replace(last, solver=solver, stats=total, error_estimate=estimate, accuracy=check)


def _differences(levels) -> list[float]:
    """Relative RMS change from each level to the next."""
    return [abs(b["rms"] - a["rms"]) / abs(b["rms"]) if b["rms"] else abs(b["rms"] - a["rms"])
            for a, b in zip(levels, levels[1:])]


def _estimate(d: list[float]) -> float:
    """Error estimate of the last level from the differences d (two at least).

    The last difference, undivided, but at least a tenth of the one before:
    RMS(DELTA) converges about linearly in DELTA (d_rs = 0.05 d_rs0: a tenfold
    drop per decade, 0.12, 0.11, 0.10, 0.10), so a larger drop is partly chance
    (spring cores wander: s_rt = 0.22 dropped 100x, then rose 3x).
    """
    return max(d[-1], d[-2] / 10)


def _converged(levels, accuracy: float) -> bool:
    d = _differences(levels)
    return len(d) >= 2 and _estimate(d) <= accuracy


def _limit(levels, accuracy: float, fixed: bool) -> tuple[float | None, str]:
    """(error estimate, verdict) of a finished sequence of levels; estimate None = failed.

    Converged: `_estimate` within accuracy. Not converged (floor or budget
    reached) but bounded: `_estimate` all the same, a looser error bar. Bounded
    means three levels at least and a last difference at most twice the
    largest before it (the sequence settles or wanders in a band; more than
    that is a divergence). Otherwise no bound: failed.
    """
    d = _differences(levels)
    if fixed:
        if len(d) == 1:
            return d[0], "tolerance check: the RMS change from rtol to rtol/10"
        return None, "fixed DELTA: the run and its tolerance check did not both finish"
    reached = f"DELTA {levels[-1]['delta']:g}" if levels else "no DELTA"
    if _converged(levels, accuracy):
        return _estimate(d), (f"converged at {reached}: error estimate {_estimate(d):.2g} "
                              f"<= accuracy {accuracy:g}")
    if len(d) < 2:
        return None, (f"DELTA continuation without a bound: {len(levels)} level(s) solved, "
                      f"reached {reached}" + (f", last difference {d[-1]:.2g}" if d else ""))
    if d[-1] > 2.0 * max(d[:-1]):
        return None, (f"DELTA continuation diverging: reached {reached}, "
                      f"last difference {d[-1]:.2g} more than twice all before "
                      f"({', '.join(f'{x:.2g}' for x in d[:-1])})")
    return _estimate(d), (f"not converged to accuracy {accuracy:g}: reached {reached}, "
                          f"bounded, error estimate {_estimate(d):.2g}")
