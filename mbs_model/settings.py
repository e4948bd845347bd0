"""How the multibody model is solved: `Settings` (a firetruck_core.Scenario plus the MBS's
solver options), its defaults from the accuracy, and `REFERENCE`, the previous default."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import exudyn as exu

from firetruck_core import Scenario

from .truck import METHODS, USER_FUNCTIONS

PATHS = ("auto", "explicit", "stiff")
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


@dataclass(frozen=True)
class Settings(Scenario):
    """How the multibody model is solved, on top of what is simulated (`Scenario`).

    Parameters
    ----------
    gravity, rear_road, grid, rms_t_start, linear_core, road
        What is simulated, as for the analytic model: see `firetruck_core.Scenario`.
        `linear_core` > 0 fixes DELTA on either path, without continuation; 0 = the
        spec's laws, reached on the stiff path as the limit DELTA -> 0.
    user_functions : str
        "symbolic" (exudyn.symbolic expressions evaluated in C++, the default) or "python".
    path : str
        "auto" (`choose_path`, the default), "explicit" or "stiff" (`mbs_model.simulate`).
    method : str
        The explicit path's fixed-step RK: "RK44" (default) or "RK67".
    step_size : float or None
        The explicit path's first step (s), dividing the output step; None: from
        `accuracy` (FIRST_STEP: 1.25 ms below 1e-5, 5 ms from 1e-5 on).
    end_of_step_accelerations : bool
        x_m'' from the body's acceleration sensor at one more RHS evaluation per step
        instead of from the suspension force sensors (the same values to round-off).
    accuracy : float
        The relative RMS error a run aims at, in (0, 1): the explicit check's tolerance on
        the RMS (with `atol`) and the stiff path's stopping tolerance.
    atol : float
        The explicit check's absolute RMS tolerance (m/s^2).
    series_atol : float or None
        The explicit check's tolerance on the acceleration series (m/s^2); None:
        SERIES_ATOL_PER_ACCURACY * accuracy.
    max_refinements : int or None
        Step halvings of the explicit check, 0 to 10; None: down to FINEST_STEP (3 from
        1.25 ms, 5 from 5 ms).
    accuracy_check : bool
        False: the explicit path once at `step_size`, unchecked (the solver record says so).
    stiff_step : float
        The stiff path's first step (s), dividing the output step.
    stiff_refinements : int
        Step halvings of the stiff path's check after the comparison against 2h, 0 to 10
        (each doubles the cost of the run before; the default 2 ends the implicit
        trapezoidal rule at 0.125 ms; none for RK44 on spring cores, `stiff`).
    max_steps, max_wall_s : int, float
        Budgets over all runs of one call (exceeded: failed, or on the stiff path the
        continuation stops where it is).

    Raises
    ------
    ValueError
        The message names the option that is out of range or of the wrong kind, or the
        combination neither path can run.

    Examples
    --------
    >>> from mbs_model import REFERENCE, Settings
    >>> Settings().step_size, Settings(accuracy=1e-5).step_size
    (0.00125, 0.005)
    >>> Settings(**REFERENCE).end_of_step_accelerations
    True
    """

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
        super().__post_init__()
        if not (isinstance(self.accuracy, (int, float)) and math.isfinite(self.accuracy)
                and 0 < self.accuracy < 1):
            raise ValueError(f"accuracy = {self.accuracy!r} must be finite and in (0, 1) "
                             "(relative RMS tolerance of the accuracy check)")
        self._fill_defaults()
        self._check_choices()
        self._check_steps()
        self._check_tolerances_and_budgets()

    def _fill_defaults(self) -> None:
        """step_size, max_refinements and series_atol not given: from the accuracy."""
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

    def _check_choices(self) -> None:
        """The options that name one of a few choices, and the switches."""
        if self.user_functions not in USER_FUNCTIONS:
            raise ValueError(f"user_functions {self.user_functions!r} is not one of "
                             f"{', '.join(USER_FUNCTIONS)}")
        if self.path not in PATHS:
            raise ValueError(f"path {self.path!r} is not one of {', '.join(PATHS)}")
        if self.method not in METHODS:
            raise ValueError(f"method {self.method!r} is not one of {', '.join(METHODS)} "
                             "(fixed-step explicit Exudyn solvers)")
        if not isinstance(self.end_of_step_accelerations, bool):
            raise ValueError(f"end_of_step_accelerations = {self.end_of_step_accelerations!r} "
                             "must be True or False")
        if not isinstance(self.accuracy_check, bool):
            raise ValueError(f"accuracy_check = {self.accuracy_check!r} must be True or False")
        if self.path == "stiff" and not self.accuracy_check:
            raise ValueError("accuracy_check = False needs path 'explicit' or 'auto' (the "
                             "stiff path's continuation and step check are its result)")

    def _check_steps(self) -> None:
        """Both first steps divide the output step (every sample lands on the grid)."""
        dt = self.grid.dt
        for name in ("step_size", "stiff_step"):
            h = getattr(self, name)
            per_sample = dt / h if isinstance(h, (int, float)) and h > 0 else math.nan
            if not (math.isfinite(per_sample) and 0 < h <= dt
                    and abs(per_sample - round(per_sample)) < 1e-9 * per_sample):
                raise ValueError(f"{name} = {h!r} must be in (0, {dt:g}] s and divide "
                                 f"the output step dt = {dt:g} s a whole number of times")

    def _check_tolerances_and_budgets(self) -> None:
        for name in ("atol", "series_atol"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0 (m/s^2)")
        for name in ("max_refinements", "stiff_refinements"):
            value = getattr(self, name)
            if not (isinstance(value, int) and 0 <= value <= 10):
                raise ValueError(f"{name} = {value!r} must be an integer in [0, 10]")
        if not (isinstance(self.max_steps, int) and self.max_steps >= 1):
            raise ValueError(f"max_steps = {self.max_steps!r} must be an integer >= 1")
        if not (math.isfinite(self.max_wall_s) and self.max_wall_s > 0):
            raise ValueError(f"max_wall_s = {self.max_wall_s!r} must be finite and > 0")

    def solver_record(self) -> dict:
        """The solver part of a result's provenance (the run adds what it used)."""
        return {"library": "exudyn", "exudyn_version": exu.__version__,
                "solver": "MainSolverExplicit", "method": self.method,
                "step_size": self.step_size, "user_functions": self.user_functions,
                "end_of_step_accelerations": self.end_of_step_accelerations,
                **self.road.record(),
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
