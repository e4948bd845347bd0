"""Single runs of one or more models side by side, and the modes of the trucks.

`run_models` runs each model once at its base point and compares it with the first;
`modes` linearises the trucks at rest and pairs their modes by shape.
"""

from __future__ import annotations

from firetruck_core.jsonio import jsonable, null_nonfinite
from firetruck_core.parameters import as_parameter_set

from compare.engine import model_rungs, models
from compare.engine.plan import MODEL_CHOICES, Plan, model_names


def base_point(models_, base):
    """The base point of a study's models: the trucks' as a parameter set (a set, changes
    over nominal, or None), a user model's as the changes to its parameters.

    Parameters
    ----------
    models_ : str, model object or sequence
        The models (`model_names`).
    base : ParameterSet, mapping or None
        As given.

    Returns
    -------
    ParameterSet or mapping or None

    Example
    -------
    >>> base_point("both", {"m": 7000.0}).m
    7000.0
    """
    specs = model_names(models_)
    if all(isinstance(m, str) and m in models.TRUCKS for m in specs):
        return as_parameter_set(base)
    return base


def run_models(model, params=None, *, kinematics: str | None = None, **options) -> dict:
    """One run of each model named, side by side: the trucks' full record, a model of yours'
    outcome, and each model's relative difference from the first (the reference).

    Parameters
    ----------
    model : str or sequence
        As for `OAT` (``"both"``, ``"analytic,MODULE:NAME"``, ...).
    params : mapping, optional
        The trucks' point (as for `parameters`), or changes to a model of yours' nominal
        values.
    kinematics, **options
        The trucks' (as for `simulate`).

    Returns
    -------
    dict
        ``models`` (names, the reference first), ``runs`` (name -> the record ``simulate
        --json`` prints: a truck's `Response.summary`, a model of yours' status, output,
        reason, error estimate) and ``rel_diff`` (name -> relative difference from the
        reference's output; None where either failed).

    Example
    -------
    >>> run_models("quarter_car.ode:model,quarter_car.mbs:model")["rel_diff"]  # doctest: +SKIP
    """
    # The plan resolves the models, their base point and options as a study does (its
    # levels are not used: each model runs once, at the base point).
    plan = Plan(models=model_names(model), params=None, levels=(99, 100),
                base=base_point(model, params), kinematics=kinematics,
                options=models.options_from_python(options))
    runs, values = {}, {}
    for name in plan.models:
        obj = plan.model(name)
        if isinstance(obj, models.Truck):
            response = obj.simulate()
            runs[name] = response.summary()
            values[name] = response.rms if response.ok else None
            continue
        outcome = model_rungs.value(obj, dict(plan.base))
        runs[name] = {"model": name, "status": outcome.status, "output": outcome.output,
                      "reason": outcome.reason,
                      "error_estimate": models.stored_estimate(outcome.error_estimate),
                      "params": dict(plan.base)}
        values[name] = outcome.output if outcome.ok else None
    ref = values[plan.models[0]]
    rel = {m: (None if ref is None or v is None else abs(v - ref) / abs(ref) if ref else
               abs(v)) for m, v in values.items()}
    return jsonable({"models": list(plan.models), "runs": runs, "rel_diff": rel},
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

    names = MODEL_CHOICES.get(model) if isinstance(model, str) else None
    if names is None:
        raise ValueError(f"model {model!r}: choose from {', '.join(MODEL_CHOICES)}")
    params = as_parameter_set(params)
    out = {}
    for m in names:
        r = models.modes(m, params, gravity)
        out[m] = {k: r[k] for k in ("frequencies_hz", "damping_ratios", "shapes", "names",
                                    "linearisation")}
    if len(names) == 2:
        out["comparison"] = compare_modes(out[names[0]], out[names[1]])
    return jsonable(out, null_nonfinite)
