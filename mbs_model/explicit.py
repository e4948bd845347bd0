"""The multibody model's explicit path: fixed-step RK with the step-halving accuracy check.

Every result is computed at h and at 2h and accepted when the RMS and the acceleration
series agree within the tolerances (`mbs_model.simulate`'s module doc); otherwise the step
is halved up to `max_refinements` times, then the run is refused (failed, or with path
"auto" handed to the stiff path with its finest run).
"""

from __future__ import annotations

import numpy as np

from firetruck_core import AccuracyCheck, ParameterSet, rms_of
from firetruck_core.metrics import T_START_SLACK

from .runs import Budget, Diverged, SolveFailed, accepted, refused
from .settings import Settings
from .truck import Truck

# An order-2 method's RMS difference shrinks by about 4 per step halving: a faster fall is two
# errors that happen to agree (lambda at 5 %: RMS 8.7e-6 off at 2.5 ms, 1.2e-5 at 1.25 ms,
# differing by 3e-6), so after a halving the estimate is at least the previous one / 4.
HALVING_FALL = 4.0

RMS_BLOCKS = 10


def rms_change(fine, coarse, t_start: float) -> float:
    """Bound on |RMS(fine) - RMS(coarse)|, robust to errors that cancel over the record.

    The RMS record is cut into RMS_BLOCKS blocks and the changes of their sums of squares
    are added in absolute value: to first order this bounds the change of the RMS from
    above, and a step-size error cannot hide by cancelling between early and late blocks.

    Parameters
    ----------
    fine, coarse : tuple
        (time, states, x_m'', RMS) of two runs on the same grid.
    t_start : float
        The RMS's start (`rms_t_start`).

    Returns
    -------
    float
        The bound (m/s^2); |RMS(coarse)| when RMS(fine) is 0.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 101)
    >>> a, b = np.sin(t), 1.01 * np.sin(t)
    >>> fine = (t, None, a, float(np.sqrt(np.mean(a * a))))
    >>> coarse = (t, None, b, float(np.sqrt(np.mean(b * b))))
    >>> f"{rms_change(fine, coarse, 0.0) / fine[3]:.3f}"  # 1 % larger everywhere
    '0.010'
    """
    keep = fine[0] >= t_start - T_START_SLACK
    a, b = fine[2][keep], coarse[2][keep]
    if fine[3] == 0.0:
        return abs(coarse[3])
    change = sum(abs(np.sum(x * x) - np.sum(y * y))
                 for x, y in zip(np.array_split(a, RMS_BLOCKS), np.array_split(b, RMS_BLOCKS)))
    return change / (2.0 * a.size * fine[3])


def explicit_path(params: ParameterSet, settings: Settings, system: Truck, budget: Budget,
                  why: str):
    """Run the explicit path: RK at `settings.step_size`, checked by step halving.

    Parameters
    ----------
    params : ParameterSet
        The truck, already set on `system`.
    settings : Settings
        The run's settings (method, step_size, the check's tolerances and halvings).
    system : Truck
        The re-parameterised system to integrate.
    budget : Budget
        The call's step and wall-time budgets.
    why : str
        Why this path (the record's "path_reason").

    Returns
    -------
    response : Response
        ok with the check's RMS estimate as `error_estimate` (None unchecked), or failed.
    refused : bool
        Failed by the accuracy check after at least one step halving (not by a budget
        or by a solver error): the stiff path may take over.
    finest : tuple or None
        When refused: (h, run, RMS estimates of every comparison) of its finest stable run.
    """
    solver = {**settings.solver_record(), "path": "explicit", "path_reason": why}
    estimates, tried, diverged = [], [], {}
    attempt = _attempts(settings, system, budget, tried, diverged)

    def fail(reason: str, refusal: bool = False):
        finest = (h, fine, estimates) if refusal and fine is not None else None
        return refused(params, solver, reason, budget, _check(settings, solver)), refusal, finest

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

    check = _check(settings, solver)
    return accepted(params, settings, solver, fine, budget, check.estimate, check), False, None


def _check(settings: Settings, solver: dict) -> AccuracyCheck:
    """The step-halving check as the run's record: its last comparison (written by
    `_halving_check` to solver["accuracy"]) passed or not, with its relative RMS estimate;
    no verdict without the check, or before its first comparison."""
    last = solver.get("accuracy")
    if not (settings.accuracy_check and isinstance(last, dict)):
        return AccuracyCheck(asked=settings.accuracy)
    return AccuracyCheck(asked=settings.accuracy, reached=last["passed"],
                         estimate=last.get("rms_estimate_rel"))


def _attempts(settings: Settings, system: Truck, budget: Budget, tried: list, diverged: dict):
    """attempt(h): one integration at step h within the budgets, (time, states, acc, rms), or
    None where the fixed step is unstable (a smaller one may not be; the reason goes to
    `diverged`); every h tried goes to `tried`."""
    grid = settings.grid

    def attempt(h: float):
        tried.append(h)
        try:
            budget.check(int(round(grid.t_end / h)), h)
            t, Y, acc, steps, evaluations, wall = system.run(
                settings.method, h, grid.t_end, grid.dt, settings.end_of_step_accelerations)
            budget.add(steps, evaluations, h)
        except Diverged as exc:
            diverged[h] = str(exc)
            return None
        return t, Y, acc, rms_of(t, acc, settings.rms_t_start)

    return attempt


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

