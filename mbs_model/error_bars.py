"""The stiff path's error bars: from a sequence of RMS values that should converge (the DELTA
continuation, step halving) to the error of its last value, or no bound.

The rules and the measurements behind them: docs/mbs.md, "The stiff path".
"""

from __future__ import annotations

import math

# When the acceleration series at h and 2h differ by more than this fraction of the RMS (RMS
# of the difference / RMS), the runs are outside the range where an RMS change estimates the
# error (at s_rs = 0.0725, DELTA 1e-6, RK44 at 31 and 62 us: series 2.7 m/s^2 apart, RMS
# change 1.1e-2, the difference from the analytic model 3.9e-2); that spread, which bounds
# |RMS(h) - RMS(2h)| (triangle inequality), is then the step error bar.
NON_ASYMPTOTIC = 0.1


def differences(values: list[float]) -> list[float]:
    """Relative change from each RMS to the next (relative to the later one; absolute where
    the later one is 0).

    Examples
    --------
    >>> differences([1.0, 2.0, 2.0])
    [0.5, 0.0]
    """
    return [abs(b - a) / abs(b) if b else abs(b - a) for a, b in zip(values, values[1:])]


def converged(values: list[float], accuracy: float) -> bool:
    """Three levels at least, the last difference within accuracy and below the one before.

    Examples
    --------
    >>> converged([1.0, 1.01, 1.0101], 1e-3), converged([1.0, 1.01], 1e-1)
    (True, False)
    """
    d = differences(values)
    return len(d) >= 2 and d[-1] <= accuracy and d[-1] < d[-2]


def not_falling(values: list[float]) -> bool:
    """At least two differences, the last no smaller than the one before."""
    d = differences(values)
    return len(d) >= 2 and d[-1] >= d[-2]


def wandering(values: list[float]) -> bool:
    """The differences rise again without exceeding an earlier one (`sequence_error`).

    Examples
    --------
    >>> wandering([0.8087391973, 0.7905937515, 0.7928032879, 0.7871419574])  # s_rs 5 %
    True
    """
    d = differences(values)
    return len(d) >= 3 and d[-1] >= d[-2] and d[-1] <= max(d[:-2])


def step_error(prior: list[float], checks: list[dict], target: float,
               spring_cores: bool) -> tuple[float | None, str]:
    """The step error of the stiff path's step check, and its verdict.

    RK44 on spring cores: the larger of the RMS change against 2h and the series spread
    (RMS of the difference / RMS, which bounds the RMS change): there the RMS change
    understates the error and halving does not converge (measured: docs/mbs.md, the stiff
    path). Otherwise `sequence_error` of the estimates, or the spread where it exceeds
    NON_ASYMPTOTIC and that.

    Parameters
    ----------
    prior : list of float
        The explicit path's relative RMS estimates, when the stiff path continues its
        halving (else empty).
    checks : list of dict
        The step check's comparisons ("rms_estimate_rel", "series_spread_rel").
    target : float
        The error aimed at.
    spring_cores : bool
        RK44 on spring cores.

    Returns
    -------
    error : float or None
        The relative step error; None: no bound.
    verdict : str
        How it was reached.

    Examples
    --------
    >>> checks = [{"rms_estimate_rel": 5.6e-5, "series_spread_rel": 1.0e-3}]
    >>> step_error([], checks, 1e-4, spring_cores=True)[0]
    0.001
    """
    estimates = prior + [c["rms_estimate_rel"] for c in checks]
    spread = checks[-1]["series_spread_rel"] if checks else 0.0
    if spring_cores and checks:
        error = max(estimates[-1], spread)
        return error, (f"RK44 on spring cores: the larger of the RMS change "
                       f"{estimates[-1]:.2g} and the series spread {spread:.2g} against 2h")
    error, verdict = sequence_error(estimates, target)
    if error is not None and spread > NON_ASYMPTOTIC and spread > error:
        error = spread
        verdict += (f"; the acceleration series differ by {spread:.2g} of the RMS between the "
                    f"last two steps (beyond {NON_ASYMPTOTIC:g}: outside the asymptotic range), "
                    "the error bar")
    return error, verdict


def delta_error(values: list[float], accuracy: float, continued: bool,
                spring_cores: bool = False) -> tuple[float | None, str]:
    """The DELTA error of the continuation's RMS values, and its verdict.

    Wandering values (`wandering`: an ill-conditioned limit) and, on spring cores, any
    sequence that stops falling (`not_falling`: their levels run at different steps, so
    their differences carry RK44's step error) get the range of all values as the error
    bar: the last differences did not cover the error there (measured: docs/mbs.md, the
    stiff path). Otherwise `sequence_error` of the differences, three levels at least.

    Parameters
    ----------
    values : list of float
        The RMS of each DELTA level, coarsest first.
    accuracy : float
        The error aimed at.
    continued : bool
        A DELTA continuation (else one level, error 0).
    spring_cores : bool
        RK44 on spring cores.

    Returns
    -------
    error : float or None
        The relative DELTA error; None: no bound (the run fails).
    verdict : str
        How it was reached.

    Examples
    --------
    >>> falling = [0.5038202799, 0.5049617717, 0.5050079151, 0.5050100586]  # d_rs 5 %
    >>> f"{delta_error(falling, 1e-5, True)[0]:.2g}"
    '4.2e-06'
    >>> delta_error([0.70, 0.71, 0.74], 1e-5, True)[0] is None  # growing: no bound
    True
    """
    if not continued:
        return 0.0, "one level (no DELTA continuation)"
    if len(values) < 3:
        return None, (f"DELTA continuation without a bound: {len(values)} level(s) solved, "
                      "three at least are needed")
    if wandering(values) or (spring_cores and not_falling(values)):
        # An ill-conditioned limit (s_rs = 0.0725), or step noise (spring cores): the bar is
        # everything the continuation saw, not the last differences.
        error = (max(values) - min(values)) / abs(values[-1])
        shown = ", ".join(f"{x:.2g}" for x in differences(values))
        why = ("wandering, an ill-conditioned limit" if wandering(values) else
               "not falling; spring-core levels run at different steps, their differences "
               "carry RK44's step error")
        return error, (f"DELTA continuation: differences {shown}, {why}: error bar "
                       f"{error:.2g}, the range of all levels' RMS")
    error, verdict = sequence_error(differences(values), accuracy, at_least=2)
    return error, f"DELTA continuation: {verdict}"


def sequence_error(d: list[float], target: float,
                   at_least: int = 1) -> tuple[float | None, str]:
    """The error of the last value of a sequence that should converge (DELTA -> 0, or step
    halving), from the differences between its consecutive values, and its verdict.

    Fewer than `at_least` differences: no bound. Within target (falling if more than one):
    the last difference, undivided (a guide: the last value's error is the tail of the
    differences still to come); a single one beyond target too (the undivided halving
    estimate the explicit check uses). Beyond target, falling (ratio r = d[-1]/d[-2]
    below 1): the geometric tail d[-1] * r / (1 - r), and at least d[-1] (RMS(DELTA) and the
    step error fall about geometrically, docs/mbs.md). Not falling, but no larger than the
    largest one before (a wandering sequence, e.g. a tolerance-sensitive response): the
    larger of the last two (the DELTA continuation takes the range of its levels instead,
    `delta_error`). A growing one: no bound.

    Parameters
    ----------
    d : list of float
        The relative differences (`differences`).
    target : float
        The error aimed at.
    at_least : int
        The fewest differences that give a bound.

    Returns
    -------
    error : float or None
        The relative error; None: no bound.
    verdict : str
        How it was reached.

    Examples
    --------
    >>> sequence_error([1e-3, 1e-4], 1e-5)[0]  # falling tenfold: the geometric tail, >= d[-1]
    0.0001
    """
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
