"""The order rung: a model's observed order of accuracy under refinement (ASME V&V 20,
Roache; Celik et al. 2008), for any model that declares `formal_order` (float) and
`refine(r)` (the same model with its discretisation r times finer: a fixed step h becomes
h / r).

The model runs at r = 1, 2, 4 at the nominal point and at the worst point of the agreement
sample; `compare.analysis.order.observed_order` turns the three outputs into the observed
order, the Richardson-extrapolated value, the GCI of the finest run and the asymptotic-range
ratio. The rung passes when every point converges monotonically with
|p - formal_order| <= the order tolerance (0.5 unless set) and a GCI within the accuracy
asked (the model's own `accuracy` when it declares one, else the agreement tolerance);
oscillating or diverging convergence fails, said as such.
"""

from __future__ import annotations

import math
import numbers
import time

from compare.analysis.order import observed_order
from compare.engine.model_rungs import _target
from compare.engine.rungs import Rung

ORDER_TOL = 0.5  # |p - formal_order|, after Roache: the observed order is an estimate
LEVELS = (1, 2, 4)


# The members the rung reads, through these two functions only (the model protocol's
# optional members `formal_order` and `refine`), on the model's own object (`_target`).
def declares_order(model) -> bool:
    """Whether `model` declares either order member (then the rung applies and must run).

    Parameters
    ----------
    model : UserModel or object

    Returns
    -------
    bool
    """
    target = _target(model)
    return getattr(target, "formal_order", None) is not None or hasattr(target, "refine")


def _order_members(model):
    """(formal_order, refine) of `model`, or a reason why they are not usable."""
    target = _target(model)
    order, refine = getattr(target, "formal_order", None), getattr(target, "refine", None)
    if isinstance(order, bool) or not isinstance(order, numbers.Real) \
            or not math.isfinite(order) or order <= 0:
        return None, f"formal_order is {order!r:.40}, not a finite number > 0"
    if not callable(refine):
        return None, "it declares formal_order but no refine(r) method"
    return (float(order), refine), ""


def _refined(model, refine, r: int, wrap):
    """The model r times finer, wrapped as a model; or the reason it is not one."""
    if r == 1:
        return model, ""
    try:
        finer = refine(r)
    except Exception as exc:  # the model's own fault: the rung's finding
        return None, f"refine({r}) raised {type(exc).__name__}: {exc}"
    try:
        return wrap(finer, f"{model.name} refined x{r}"), ""
    except ValueError as exc:
        return None, f"refine({r}) returned no model: {exc}"


def _estimate(model, refine, point: dict, value, wrap):
    """The OrderEstimate at `point`, or the reason the three runs could not be made."""
    outputs = []
    for r in LEVELS:
        finer, problem = _refined(model, refine, r, wrap)
        if finer is None:
            return None, problem
        outcome = value(finer, point)
        if not outcome.ok:
            return None, f"the run at refinement {r} failed: {outcome.reason}"
        outputs.append(outcome.output)
    return observed_order(*outputs, ratio=2.0), ""


def accuracy_asked(model, default: float) -> float:
    """The GCI bound: the model's own `accuracy` (a number > 0), else `default`."""
    a = getattr(_target(model), "accuracy", None)
    if isinstance(a, numbers.Real) and not isinstance(a, bool) and math.isfinite(a) and a > 0:
        return float(a)
    return default


def rung_order(model, points: list[dict], *, value, wrap, describe,
               tol: float = ORDER_TOL, gci_tol: float) -> Rung:
    """The order rung on `model` at `points` (the nominal point, the worst sampled one).

    Parameters
    ----------
    model : UserModel
        A model that declares `formal_order` and `refine` (`declares_order`).
    points : list of dict
        Where to refine (duplicates are run once).
    value : callable
        (model, point) -> Outcome, the ladder's guarded call.
    wrap : callable
        (object, name) -> model, how the ladder wraps what `refine` returns.
    describe : callable
        (point) -> str, how the ladder names a point.
    tol : float
        The largest |observed - formal| order that passes.
    gci_tol : float
        The largest GCI of the finest run (relative) that passes.

    Returns
    -------
    Rung
        measured: the observed order farthest from the formal one; tolerance: the formal
        order (criterion "within tol of").

    Example
    -------
    >>> rung_order(model, [nominal], value=value, wrap=wrap, describe=str,
    ...            gci_tol=1e-4)   # doctest: +SKIP
    """
    start = time.perf_counter()
    members, problem = _order_members(model)
    criterion = f"within {tol:g} of"
    if members is None:
        return Rung("order", math.nan, math.nan, False, f"{model.name}: {problem}",
                    criterion=criterion, wall_s=time.perf_counter() - start)
    formal, refine = members
    unique = [p for i, p in enumerate(points) if p not in points[:i]]
    worst, findings, passed = None, [], True
    for point in unique:
        estimate, problem = _estimate(model, refine, point, value, wrap)
        where = describe(point)
        if estimate is None:
            return Rung("order", math.nan, formal, False, f"{model.name} at {where}: {problem}",
                        criterion=criterion, wall_s=time.perf_counter() - start)
        ok = estimate.monotone and abs(estimate.order - formal) <= tol \
            and estimate.gci <= gci_tol
        passed &= bool(ok)
        findings.append(f"at {where}: {estimate.describe()}")
        if not estimate.monotone:
            worst = math.nan
        elif worst is None or (not math.isnan(worst)
                               and abs(estimate.order - formal) > abs(worst - formal)):
            worst = estimate.order
    return Rung("order", worst, formal, passed,
                f"{model.name}, formal order {formal:g}, refinement 1, 2, 4 (GCI Fs 1.25, "
                f"within {gci_tol:g} asked); " + "; ".join(findings), criterion=criterion,
                wall_s=time.perf_counter() - start)
