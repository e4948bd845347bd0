"""Simulation of the multibody model: two paths, chosen per run, each with an accuracy check.

Modules: `settings` (Settings), `truck` (the Exudyn system, its force laws in `laws`, a
profile road through `road_windows`), `runs` (budgets, failures, responses), the paths
`explicit` and `stiff` (its error bars: `error_bars`); here the choice between them.

explicit  fixed-step explicit RK (RK44) on the spec's force laws, with a step-halving accuracy
          check (below; `explicit.explicit_path`). The default wherever the force-law
          exponents allow it.
stiff     the spec's model as the limit DELTA -> 0 of the model with a linear core of width
          DELTA (`laws.core_values`), for force-law exponents well below 1 (and for runs the
          explicit check refuses): a DELTA continuation, then step halving at the last DELTA;
          the run returns the last RMS with `error_estimate` (see `stiff.stiff_path`).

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

from firetruck_core import AccuracyCheck, Drive, ParameterSet, Response, SolverStats, failed

from . import error_bars
from .explicit import explicit_path
from .laws import POWER_LAWS, exponents_below_one
from .road_windows import window_size
from .runs import KINEMATICS, MODEL, Budget
from .settings import REFERENCE, Settings  # noqa: F401  (exported by the package)
from .stiff import DELTAS, SETTLED, stiff_path  # noqa: F401  (DELTAS, SETTLED: tests)
from .truck import Truck

# The names tests import from here, from before the paths had modules of their own.
NON_ASYMPTOTIC = error_bars.NON_ASYMPTOTIC
_delta_error, _step_error, _wandering = (error_bars.delta_error, error_bars.step_error,
                                         error_bars.wandering)

# Measured choice (figures: python benchmarks/bench_mbs.py --region-only).
STIFF_BELOW = 0.6  # auto: the stiff path when the smallest force-law exponent is below this

# One Exudyn system per user-function kind and process, re-parameterised for every run
# (a fresh SystemContainer per run leaks memory with symbolic user functions).
_TRUCKS: dict[tuple, Truck] = {}


def truck(user_functions: str = "symbolic", gravity: bool = False,
          rear_road: str = "as-written", cores: tuple[str, ...] = (), window: int = 0) -> Truck:
    """This process's system for the given user-function kind and model options, built on
    first use.

    Parameters
    ----------
    user_functions : str
        "symbolic" or "python".
    gravity, rear_road : bool, str
        The model options: they decide which terms the force laws contain.
    cores : tuple of str
        The exponents whose laws have the linear core, for the stiff path and a fixed
        `linear_core` (`exponents_below_one`).
    window : int
        0 for the sine road, else a sampled profile read through windows of that many
        spline pieces (`window_size`).

    Returns
    -------
    Truck
        The same object for the same arguments within a process.

    Examples
    --------
    >>> truck("symbolic") is truck("symbolic")
    True
    """
    key = (user_functions, gravity, rear_road, tuple(cores), window)
    if key not in _TRUCKS:
        _TRUCKS[key] = Truck(*key)
    return _TRUCKS[key]


def choose_path(params: ParameterSet, settings: Settings) -> tuple[str, str]:
    """The path a run starts on, and why (recorded in the result).

    "auto" takes the stiff path when the smallest force-law exponent is below STIFF_BELOW
    (where the explicit check fails almost always, measured on the study), otherwise the
    explicit path; `simulate` hands an explicit run that fails its check after step halving
    to the stiff path. Without the accuracy check: the explicit path, once.

    Parameters
    ----------
    params : ParameterSet
        The truck.
    settings : Settings
        Its `path` and `accuracy_check`.

    Returns
    -------
    tuple of str
        ("explicit" or "stiff", the reason).

    Examples
    --------
    >>> from firetruck_core import nominal
    >>> choose_path(nominal().replace(d_rs=0.3), Settings())
    ('stiff', 'smallest force-law exponent 0.3 < 0.6')
    """
    if settings.path != "auto":
        return settings.path, "asked for"
    if not settings.accuracy_check:
        return "explicit", "accuracy_check=False: one explicit run, unchecked"
    n_min = min(params[n] for _, n in POWER_LAWS)
    if n_min < STIFF_BELOW:
        return "stiff", f"smallest force-law exponent {n_min:g} < {STIFF_BELOW:g}"
    return "explicit", f"smallest force-law exponent {n_min:g} >= {STIFF_BELOW:g}"


def simulate(params: ParameterSet, settings: Settings | None = None) -> Response:
    """Simulate the multibody model on the path `choose_path` picks (module doc).

    Parameters
    ----------
    params : ParameterSet
        The truck.
    settings : Settings or None
        What to simulate and how; None: Settings().

    Returns
    -------
    Response
        model "mbs", kinematics "exact": ok with `error_estimate`, or failed with the
        reason (a road that does not cover the record, a refused check, a budget).

    Examples
    --------
    >>> from firetruck_core import OutputGrid, nominal
    >>> r = simulate(nominal(), Settings(grid=OutputGrid(t_end=1.0)))
    >>> r.status, r.solver["path"], r.time.size
    ('ok', 'explicit', 101)
    """
    settings = settings or Settings()
    stats = SolverStats()
    budget = Budget(settings, stats)
    road = settings.road.road(params)
    try:
        Drive.of(params, settings.rear_road, road).check_covers(settings.grid.t_end)
    except ValueError as exc:
        return failed(MODEL, KINEMATICS, params, settings.solver_record(), str(exc), stats,
                      AccuracyCheck(asked=settings.accuracy))
    # the largest step any path takes: the explicit check's 2h, the stiff path's first step
    window = window_size(road, params.v_ms, max(2.0 * settings.step_size, settings.stiff_step))

    def system(core: bool) -> Truck:
        """The system for this run; core: with the linear core on the laws whose exponent is
        below 1 (the only ones it changes, `laws.core_values`)."""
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
        response, refused, finest = explicit_path(params, settings,
                                                  system(settings.linear_core > 0), budget, why)
        if not (settings.path == "auto" and refused):
            return response
        # Refused by its check after step halving (the error does not fall fast enough, or
        # every step tried was unstable): the stiff path, which records this attempt.
        explicit = {k: response.solver[k] for k in ("accuracy", "steps_tried")}
        core = bool(exponents_below_one(params)) or settings.linear_core > 0
        return stiff_path(params, settings, system(core), budget,
                          f"the explicit path failed its check: {response.reason}",
                          {**explicit, "reason": response.reason}, finest)
    return stiff_path(params, settings, system(True), budget, why, None, None)
