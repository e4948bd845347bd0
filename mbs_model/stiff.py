"""The multibody model's stiff path (`stiff_path`): the spec's model as the limit DELTA -> 0
of the laws with a linear core of width DELTA (`laws.core_values`), for force-law exponents
well below 1 and for runs the explicit check refuses. The error bars are `error_bars`'.

Integrator, from the exponents: where a damper law has an exponent below 1 its core is a
damper of slope up to c * DELTA**(d - 1), far beyond any explicit step (h < 2.8 m / slope),
so Exudyn's implicit trapezoidal rule with Newton (`Truck.run_implicit`) at `stiff_step`.
Otherwise the cores are stiff springs whose oscillation (omega = sqrt(slope / mass),
`laws.core_frequency`) the solution really contains and the integrator must resolve (the
trapezoidal rule at steps that do not is far off, RK44 converges there: docs/mbs.md), so
RK44 at the largest step stiff_step / 2**k with omega * h <= CORE_STEP_PHASE. The same rule
bounds the implicit step where spring cores exist too.

Continuation (linear_core = 0 and an exponent below 1): DELTA = DELTAS[...][0], [1], ...
each a full run at its first step, until two consecutive RMS differ by at most `accuracy`
(relative) and less than the difference before (`error_bars.delta_error`); a level that
fails (e.g. Newton at its minimum step) or would not fit the budgets together with its step
check ends the sequence at the level before; on spring cores so does a level whose DELTA
error is small against its step error (SETTLED: its step check then runs after it, before
the next level). Fixed DELTA (linear_core > 0), or no exponent below 1: one level, no DELTA
error; for a run the explicit check refused that level is the explicit path's finest run,
and the step check goes on halving from there (its estimates continue the explicit check's).

Step check at the last DELTA (`_step_check`): against 2h, then halving the step (up to
`stiff_refinements` times) until the RMS change against the step before (`rms_change`,
relative) is within max(accuracy, DELTA error): a step error below the DELTA error buys
nothing; series outside the asymptotic range make their spread the step error. RK44 on
spring cores: the one comparison against 2h, the step error the larger of RMS change and
series spread (`error_bars.step_error`: halving does not converge there). The
continuation's differences come from runs at the same step, whose step errors cancel.

Result: the RMS at the last DELTA and the finest step, with error_estimate = DELTA error +
step error. A run that meets `accuracy` nowhere but bounds both errors is ok with that
larger estimate; one that cannot bound them (fewer than three DELTA levels, no step
halving, or growing differences) is failed with the reason.
"""

from __future__ import annotations

import numpy as np

from firetruck_core import AccuracyCheck, ParameterSet, Response, rms_of
from firetruck_core.metrics import T_START_SLACK

from . import error_bars as bars
from .error_bars import NON_ASYMPTOTIC
from .explicit import HALVING_FALL, rms_change
from .laws import DAMPER_LAWS, SPRING_LAWS, core_frequency, exponents_below_one
from .runs import Budget, SolveFailed, accepted, refused
from .settings import Settings
from .truck import Truck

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
# Spring cores: the continuation ends at a level (from the third on, its differences falling)
# whose DELTA error (`error_bars.delta_error`) is at most 1/SETTLED of its step error
# (`error_bars.step_error`, the comparison against 2h, run after that level) when that step
# error is beyond the accuracy: a further level costs at least as much again (its step can
# only be smaller) and lowers the bar by at most 1/SETTLED at the same step; in practice the
# finer levels' bars were often wider (their cores are stiffer). Measured on the spring rows at 5, 10, .. 60 %
# (python benchmarks/bench_mbs.py --region-sample 5:60:5 --baseline <main>, one process at
# a time, alternating): walls 0.63x (s_fs 0.75, s_rs 0.55, s_ft 0.58, s_rt 0.68, with the
# per-law cores), bars e.g. s_ft 30 % 3.6e-2 -> 2.9e-3, s_rs 40 % 8.3e-4 -> 2.7e-4, wider
# at s_rs 5 % 5.6e-2 -> 1.2e-1, s_ft 40 % 2.9e-3 -> 1.0e-2, s_rt 50 % 2.5e-3 -> 6.4e-3.
SETTLED = 4.0


def stiff_path(params: ParameterSet, settings: Settings, system: Truck, budget: Budget,
               why: str, explicit_attempt: dict | None = None,
               finest: tuple | None = None) -> Response:
    """Run the stiff path: a DELTA continuation, then step halving at the last DELTA (the
    module doc says how and why).

    Parameters
    ----------
    params : ParameterSet
        The truck, already set on `system`.
    settings : Settings
        The run's settings (linear_core, accuracy, stiff_step, stiff_refinements, budgets).
    system : Truck
        The re-parameterised system, built with the cores of `exponents_below_one`.
    budget : Budget
        The call's step and wall-time budgets (an explicit attempt's use included).
    why : str
        Why this path (the record's "path_reason").
    explicit_attempt : dict or None
        The refused explicit attempt's record, if any.
    finest : tuple or None
        (h, run, RMS estimates) of the refused explicit attempt's finest run.

    Returns
    -------
    Response
        ok: the RMS at the last DELTA and the finest step, with error_estimate = DELTA
        error + step error (a run that meets `accuracy` nowhere but bounds both errors is
        ok with that larger estimate). failed: neither bounded (fewer than three DELTA
        levels, no step halving, or growing differences), with the reason.
    """
    path = _StiffPath(params, settings, system, budget, why, explicit_attempt)
    deltas, continuation = path.deltas()
    solver = path.solver
    if finest is not None and deltas == (0.0,):
        path.start_from(finest)
        deltas = ()
    stop = path.continuation(deltas, continuation == "DELTA -> 0")
    solver["levels"] = path.levels
    solver["stopped_by"] = stop
    unchecked = AccuracyCheck(asked=settings.accuracy)  # no verdict: no error bounded
    if not path.levels:
        return refused(params, solver, f"stiff path: no level solved; {stop}", budget, unchecked)
    delta_error, verdict = bars.delta_error([level["rms"] for level in path.levels],
                                            settings.accuracy, continuation == "DELTA -> 0",
                                            path.spring_cores)
    solver["delta_verdict"] = verdict
    if delta_error is None:
        return refused(params, solver, f"stiff path: {verdict}"
                       + (f"; stopped by {stop}" if stop else ""), budget, unchecked)
    return path.checked(delta_error)


class _StiffPath:
    """One stiff-path run: its integrator (from the exponents), record, solved DELTA levels
    with their runs, and the step checks of spring-core levels."""

    def __init__(self, params, settings, system, budget, why, explicit_attempt):
        self.params, self.settings, self.system, self.budget = params, settings, system, budget
        self.trapezoidal = bool(exponents_below_one(params, DAMPER_LAWS))
        self.method = "trapezoidal" if self.trapezoidal else "RK44"
        self.spring_cores = not self.trapezoidal and bool(exponents_below_one(params, SPRING_LAWS))
        self.levels, self.runs, self.prior = [], [], []
        self._checked = {}  # spring cores: level index -> its step check (_step_check's result)
        self.solver = {**settings.solver_record(), "path": "stiff", "path_reason": why,
                       "solver": "MainSolverImplicitSecondOrder" if self.trapezoidal
                       else "MainSolverExplicit",
                       "method": self.method, "continuation": self.deltas()[1],
                       "cores": exponents_below_one(params)}
        if self.trapezoidal:
            self.solver.update(spectral_radius=1.0, newton="modified, numerical Jacobian",
                               adaptive_step="halved where Newton fails; each output "
                                             "interval solved to its end")
        if explicit_attempt is not None:
            self.solver["explicit_attempt"] = explicit_attempt

    def deltas(self) -> tuple[tuple[float, ...], str]:
        """(the DELTA levels, the continuation's name)."""
        if self.settings.linear_core > 0:
            return (self.settings.linear_core,), "fixed DELTA (linear_core)"
        if exponents_below_one(self.params):
            return DELTAS[self.method], "DELTA -> 0"
        return (0.0,), "none (no force-law exponent below 1)"

    def first_step(self, delta: float) -> float:
        """stiff_step, halved until omega_core * h <= CORE_STEP_PHASE."""
        h, omega = self.settings.stiff_step, core_frequency(self.params, delta)
        while omega * h > CORE_STEP_PHASE:
            h /= 2.0
        return h

    def n_steps(self, h: float) -> int:
        return int(round(self.settings.grid.t_end / h))

    def solve(self, delta: float, h: float):
        """(time, states, acc, rms) at one DELTA and step, within the budgets."""
        grid, system = self.settings.grid, self.system
        self.budget.check(self.n_steps(h), h)
        system.set_linear_core(delta)
        if self.trapezoidal:
            t, Y, acc, steps, evaluations, _ = system.run_implicit(h, grid.t_end, grid.dt, delta)
        else:
            t, Y, acc, steps, evaluations, _ = system.run(self.method, h, grid.t_end, grid.dt,
                                                          self.settings.end_of_step_accelerations)
        self.budget.add(steps, evaluations, h)
        return t, Y, acc, rms_of(t, acc, self.settings.rms_t_start)

    def start_from(self, finest) -> None:
        """The one level (no DELTA) is the refused explicit path's finest run."""
        h, run, self.prior = finest
        self.runs.append(run)
        self.levels.append({"delta": 0.0, "step_size": h, "rms": run[3],
                            "steps": self.n_steps(h), "from": "the explicit path's finest run"})

    def continuation(self, deltas, to_zero: bool) -> str:
        """`_continuation` over `deltas` with this path's rules; why it stopped early."""
        spring = self.spring_cores
        return _continuation(deltas, self.first_step, self.solve, self.n_steps, self.budget,
                             self.settings.accuracy, self.levels, self.runs,
                             bars.not_falling if spring else bars.wandering,
                             # the level + its check: against 2h only on spring cores, else
                             # against 2h and one halving at least
                             1.5 if spring else 3.5,
                             self.settled if spring and to_zero else None)

    def check_level(self, i: int):
        """The step check of level i against 2h (spring cores: once, kept)."""
        if i not in self._checked:  # against 2h only on spring cores: the target does not matter
            level = self.levels[i]
            self._checked[i] = _step_check(self.solve, level["delta"], level["step_size"],
                                           self.runs[i], not self.prior, self.settings.accuracy,
                                           0, self.budget, self.settings.rms_t_start)
            level["step_check"] = self._checked[i][2]
        return self._checked[i]

    def settled(self, values: list[float]) -> bool:
        """Spring cores: the DELTA error is below 1/SETTLED of this level's step error, which
        is beyond the accuracy (module constant SETTLED)."""
        accuracy = self.settings.accuracy
        delta_error, _ = bars.delta_error(values, accuracy, True, True)
        if delta_error is None:
            return False
        checks = self.check_level(len(values) - 1)[2]
        step_error = bars.step_error(self.prior, checks, accuracy, True)[0] if checks else None
        if step_error is None or step_error <= accuracy or SETTLED * delta_error > step_error:
            return False
        last = self.levels[-1]
        self.solver["settled"] = (f"DELTA error {delta_error:.2g} <= step error "
                                  f"{step_error:.2g} / {SETTLED:g} at DELTA {last['delta']:g}, "
                                  f"h = {last['step_size']:g} s (beyond accuracy {accuracy:g}): "
                                  "no further level")
        return True

    def checked(self, delta_error: float) -> Response:
        """The step check at the last DELTA (on spring cores perhaps done by `settled`
        already), then the Response with error_estimate = DELTA error + step error."""
        settings, solver, levels = self.settings, self.solver, self.levels
        delta, target = levels[-1]["delta"], max(settings.accuracy, delta_error)
        if self.spring_cores:
            h, final, checks, step_stop = self.check_level(len(levels) - 1)
        else:
            h, final, checks, step_stop = _step_check(
                self.solve, delta, levels[-1]["step_size"], self.runs[-1], not self.prior,
                target, settings.stiff_refinements, self.budget, settings.rms_t_start)
        solver["step_check"] = checks
        solver["step_check_stopped_by"] = step_stop
        step_error, step_verdict = bars.step_error(self.prior, checks, target, self.spring_cores)
        solver["step_verdict"] = step_verdict
        if step_error is None:
            solver["accuracy"] = {"passed": False, "step_check": checks}
            return refused(self.params, solver,
                           f"stiff path: accuracy check failed at DELTA {delta:g}: the step "
                           f"error is not bounded ({step_verdict}; stiff_refinements = "
                           f"{settings.stiff_refinements})"
                           + (f"; stopped by {step_stop}" if step_stop else ""), self.budget,
                           AccuracyCheck(asked=settings.accuracy, reached=False))
        error = delta_error + step_error
        # a result also when the bounded error exceeds the accuracy: then uncertain
        check = AccuracyCheck(asked=settings.accuracy, reached=bool(error <= settings.accuracy),
                              estimate=error)
        solver.update(step_size=h, linear_core=delta, error_estimate=error,
                      error_parts={"delta": delta_error, "step": step_error},
                      accuracy={"passed": check.reached, "error_estimate": error})
        return accepted(self.params, settings, solver, final, self.budget, error, check)


def _continuation(deltas, first_step, solve, n_steps, budget, accuracy, levels, runs,
                  unsettled, room, settled=None) -> str:
    """Solve DELTA = deltas[0], [1], ... (each at `first_step(delta)`), appending each level's
    record to `levels` and its run to `runs`, until the RMS values converge
    (`error_bars.converged`), are `unsettled` (`error_bars.wandering`, on spring cores
    `not_falling`: more levels cost more and their bar is the range of the levels,
    `delta_error`) or, from the third level on, `settled(values)` (spring cores: see
    SETTLED). A level that fails or would not fit the budgets with a step check after it
    (`room` times its steps) ends the sequence: returns why ("" when it ended otherwise)."""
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
        if bars.converged(values, accuracy) or unsettled(values) \
                or (settled is not None and len(values) >= 3 and settled(values)):
            break
    return ""


def _step_check(solve, delta, h, run, against_coarser, target, halvings, budget, t_start):
    """Step check at the last DELTA: (h, run, checks, stopped by) of the finest run.

    First the run at h against one at 2h (half its cost; skipped after a refused explicit
    path, whose comparisons continue here: `against_coarser` False), then halving (up to
    `halvings` times: stiff_refinements, 0 for RK44 on spring cores, `error_bars.step_error`)
    while the RMS estimate (`rms_change`, relative; at least the previous one /
    HALVING_FALL, as the explicit check) is beyond `target`. Stops at once when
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
