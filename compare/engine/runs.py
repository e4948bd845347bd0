"""Single runs of one or more models side by side, and the modes of the trucks.

`run_models` runs each model once at its base point and compares it with the first (the
models resolved once, by the registry: no plan is built); `modes` linearises the trucks
at rest and pairs their modes by shape.
"""

from __future__ import annotations

from firetruck_core.jsonio import jsonable, null_nonfinite
from firetruck_core.parameters import as_parameter_set

from compare.engine import guard, models
from compare.engine.protocol import Outcome, evaluate, stored_estimate


def run_record(model, point) -> tuple[dict, Outcome]:
    """One run of `model` at `point`: the record ``simulate --json`` prints of it (a model
    with `response` whose result has a `summary`, the trucks': that summary; any other
    model: its status, outputs, reason and error estimate) and its outcome."""
    response = getattr(model, "response", None)
    if response is not None and hasattr(model, "simulate"):
        r = response(point)
        outcome = Outcome.of_response(r, tuple(model.outputs))
        return r.summary(), outcome
    try:  # guarded: the model's prints go to stderr, its exit and its max_wall_s a failure
        with guard.model_call(model):
            outcome = evaluate(model, point)
    except (Exception, guard.ModelExited) as exc:  # the model's error is its run's failure
        outcome = Outcome.failed(f"{type(exc).__name__}: {exc}")
    return {"model": model.name, "status": outcome.status, "output": outcome.output,
            "outputs": dict(outcome.values), "units": dict(model.outputs),
            "reason": outcome.reason, "error_estimate": stored_estimate(outcome.error_estimate),
            "params": dict(point)}, outcome


def run_models(model, params=None, *, kinematics: str | None = None, output: str | None = None,
               **options) -> dict:
    """One run of each model named, side by side: each model's record, and each model's
    relative difference from the first (the reference) in `output`.

    Parameters
    ----------
    model : str or sequence
        As for `OAT` (``"both"``, ``"analytic,MODULE:NAME"``, ...).
    params : mapping, optional
        The trucks' point (as for `parameters`), or changes to a model of yours' nominal
        values.
    kinematics, **options
        The trucks' (as for `simulate`).
    output : str, optional
        The output compared (default: the models' first).

    Returns
    -------
    dict
        ``models`` (names, the reference first), ``output`` and ``unit`` (the output
        compared), ``runs`` (name -> the record ``simulate --json`` prints: a truck's
        `Response.summary`, a model of yours' status, outputs, reason, error estimate) and
        ``rel_diff`` (name -> relative difference from the reference's output; None where
        either failed).

    Example
    -------
    >>> run_models("quarter_car.ode:model,quarter_car.mbs:model")["rel_diff"]  # doctest: +SKIP
    """
    objects, base = models.resolve_all(model, params, kinematics, options)
    outputs = dict(objects[0].outputs)
    output = output or next(iter(outputs))
    if output not in outputs:
        raise ValueError(f"unknown output {output!r}; the models' outputs: "
                         f"{', '.join(outputs)}")
    runs, values = {}, {}
    for obj in objects:
        runs[obj.name], outcome = run_record(obj, dict(base))
        values[obj.name] = outcome.values.get(output) if outcome.ok else None
    ref = values[objects[0].name]
    rel = {m: (None if ref is None or v is None else abs(v - ref) / abs(ref) if ref else
               abs(v)) for m, v in values.items()}
    return jsonable({"models": [o.name for o in objects], "output": output,
                     "unit": outputs[output], "runs": runs, "rel_diff": rel},
                    null_nonfinite)


def modes(model: str = "both", params=None, *, gravity: bool = False) -> dict:
    """Natural frequencies, damping ratios and mode shapes of one truck or both.

    The power laws have no finite tangent stiffness at zero deflection unless their
    exponent is 1, so a model is linearised about the static equilibrium under gravity
    (``gravity=True``, any exponents) or about zero deflection in the linear limit (spring
    exponents 1). The analytic model's Jacobian is compared with Exudyn's own eigenvalue
    computation of the multibody system.

    Parameters
    ----------
    model : {"analytic", "mbs", "both"}
        The models.
    params : ParameterSet, mapping or None
        The point (as for `parameters`).
    gravity : bool
        Linearise about the static equilibrium under gravity.

    Returns
    -------
    dict
        ``{MODEL: {"frequencies_hz": [...], "damping_ratios": [...], "shapes": [[...]],
        "names": [...], "linearisation": str}}`` with the modes in ascending frequency,
        each shape over the states x_m, phi, x_f, x_r; for both models also
        ``"comparison"`` (`firetruck_core.modes.compare_modes`, modes paired by MAC).

    Example
    -------
    >>> modes("analytic", gravity=True)["analytic"]["frequencies_hz"]   # doctest: +SKIP
    [0.962, 1.464, 7.844, 8.721]
    """
    from firetruck_core.modes import compare_modes

    names = models.MODEL_CHOICES.get(model) if isinstance(model, str) else None
    if names is None:
        raise ValueError(f"model {model!r}: choose from {', '.join(models.MODEL_CHOICES)}")
    params = as_parameter_set(params)
    out = {}
    for m in names:
        r = models.modes(m, params, gravity)
        out[m] = {k: r[k] for k in ("frequencies_hz", "damping_ratios", "shapes", "names",
                                    "linearisation")}
    if len(names) == 2:
        out["comparison"] = compare_modes(out[names[0]], out[names[1]])
    return jsonable(out, null_nonfinite)
