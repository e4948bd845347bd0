"""What the integrations of one `simulate` call share: how a run fails (`SolveFailed`,
`Diverged`), the budgets over all of them (`Budget`) and the Response a path returns."""

from __future__ import annotations

import time

from firetruck_core import AccuracyCheck, ParameterSet, Response, SolverStats, failed
from firetruck_core.metrics import response_metrics

MODEL = "mbs"
KINEMATICS = "exact"  # a body-fixed marker moves with sin(phi): the MBS has no small-angle option


class SolveFailed(Exception):
    """A run that produced no trustworthy result; the message is the reason."""


class Diverged(SolveFailed):
    """The fixed step was unstable (non-finite result): a smaller step may still succeed."""


class Budget:
    """The step and wall-time budgets over all integrations of one `simulate` call.

    Parameters
    ----------
    settings : mbs_model.Settings
        Its `max_steps` and `max_wall_s` are the budgets.
    stats : SolverStats
        The counts so far; `add` adds each integration's, and they are the call's result.

    Examples
    --------
    >>> import mbs_model
    >>> from firetruck_core import SolverStats
    >>> budget = Budget(mbs_model.Settings(max_steps=100), SolverStats())
    >>> budget.check(50, 1e-3)  # fits
    >>> budget.add(50, 200, 1e-3)
    >>> budget.check(60, 1e-3)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    mbs_model.runs.SolveFailed: step budget exceeded: a run at h = 0.001 s needs 60 steps, ...
    """

    def __init__(self, settings, stats: SolverStats):
        self.settings, self.stats, self.start = settings, stats, time.perf_counter()

    def elapsed(self) -> float:
        """Seconds since the call began."""
        return time.perf_counter() - self.start

    def check(self, n_steps: int, h: float) -> None:
        """Raise SolveFailed when a run of `n_steps` at step `h` would exceed a budget (the
        wall time is predicted from the time per step so far)."""
        s = self.settings
        if self.stats.steps + n_steps > s.max_steps:
            raise SolveFailed(f"step budget exceeded: a run at h = {h:g} s needs {n_steps} "
                              f"steps, {s.max_steps - self.stats.steps} of max_steps = "
                              f"{s.max_steps} left")
        if self.stats.steps and self.elapsed() * (1 + n_steps / self.stats.steps) > s.max_wall_s:
            raise SolveFailed(f"wall-time budget exceeded: a run at h = {h:g} s would end "
                              f"after max_wall_s = {s.max_wall_s:g} s")

    def add(self, steps: int, evaluations: int, h: float) -> None:
        """Count one finished integration; SolveFailed if the wall time is now exceeded."""
        self.stats.steps += steps
        self.stats.function_evaluations += evaluations
        if self.elapsed() > self.settings.max_wall_s:
            raise SolveFailed(f"wall-time budget exceeded: {self.settings.max_wall_s:g} s "
                              f"at h = {h:g} s")


def accepted(params: ParameterSet, settings, solver: dict, run, budget: Budget,
             estimate: float | None, check: AccuracyCheck) -> Response:
    """The ok Response of the run (time, states, x_m'', RMS) a path accepted, with its
    metrics (`firetruck_core.metrics.response_metrics`).

    Parameters
    ----------
    params : ParameterSet
        The run's parameters.
    settings : mbs_model.Settings
        Its `rms_t_start` starts the metrics.
    solver : dict
        The path's record (`Response.solver`).
    run : tuple
        (time, states, x_m'', RMS) of the accepted integration.
    budget : Budget
        Its counts, with the call's wall time, are the Response's stats.
    estimate : float or None
        The run's error estimate (None: unchecked).
    check : AccuracyCheck
        The path's accuracy check (`Response.accuracy`).

    Returns
    -------
    Response
        status "ok", "uncertain" where the check did not reach the accuracy asked for.
    """
    t, Y, acc, value = run
    response = Response(model=MODEL, kinematics=KINEMATICS, params=params, solver=solver,
                        status="ok", time=t, body_acceleration=acc, states=Y, rms=value,
                        stats=budget.stats, error_estimate=estimate, accuracy=check)
    response.metrics = response_metrics(response, settings.rms_t_start)
    budget.stats.wall_s = budget.elapsed()
    return response


def refused(params: ParameterSet, solver: dict, reason: str, budget: Budget,
            check: AccuracyCheck) -> Response:
    """The failed Response of a call, with its `reason`, the counts of `budget` and what
    its accuracy `check` recorded before it failed."""
    budget.stats.wall_s = budget.elapsed()
    return failed(MODEL, KINEMATICS, params, solver, reason, budget.stats, check)
