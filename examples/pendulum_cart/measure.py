"""Measure what the docs say of the pair and write it to `measured.json` beside this file.

    PYTHONPATH=examples python -m pendulum_cart.measure          # about 10 s

Every number that docs/verify-your-model.md and the package's README quote comes from
here: the observed orders of each integrator (refine(1), (2), (4) at the nominal point),
the energy drift without damping and the joints' residuals, the small-amplitude
frequencies against the closed form, the agreement of the two models, and how far the
broken twins are off. tests/test_pendulum_cart.py checks that the quoted numbers are the
file's (and, with --run-slow, that this script gives the file again).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from importlib.metadata import version
from pathlib import Path

import numpy as np

from . import broken, invariants, linear, mbs, ode
from .system import DT, NOMINAL

FILE = Path(__file__).with_name("measured.json")
UNDAMPED = {"c": 0.0}
SMALL = {"c": 0.0, "phi0": 0.01}  # 0.01 rad: the small-amplitude limit
OFF_NOMINAL = {"M": 1.0, "phi0": 0.75}  # where one output's leading error term nearly vanishes
# the integrators measured: name -> model
SCHEMES = {
    "ode_rk45": ode.model,
    "mbs_index2": mbs.model,
    "mbs_index3_rho0.9": replace(mbs.model, formulation="index3", spectral_radius=0.9),
    "mbs_index3_rho1": replace(mbs.model, formulation="index3", spectral_radius=1.0),
}


def observed_orders(model, point=None) -> dict:
    """p = ln((f1 - f2) / (f2 - f4)) / ln 2 of every output at `point`, and the f_r.

    Parameters
    ----------
    model : ode.PendulumCartODE or mbs.PendulumCartMBS
        Any model with `refine` and `outputs_at`.
    point : mapping, optional
        Parameter name -> value (default: the nominal point).

    Returns
    -------
    dict
        "h" (s), "formal_order", "observed" (output -> p), "error_at_h" (output ->
        Richardson's estimate of the relative error at h, |f1 - f2| 2**p / (2**p - 1) / |f1|
        with p the formal order) and "f" (output -> [f1, f2, f4]).

    Example
    -------
    >>> round(observed_orders(mbs.model)["observed"]["rms_x"], 2)  # doctest: +SKIP
    2.0
    """
    f = [model.refine(r).outputs_at(point or {}) for r in (1, 2, 4)]
    observed = {k: math.log((f[0][k] - f[1][k]) / (f[1][k] - f[2][k])) / math.log(2.0)
                for k in f[0]}
    # Richardson's estimate of the error at h from the formal order, relative to f1
    gain = 2.0 ** model.formal_order
    error = {k: abs(f[0][k] - f[1][k]) * gain / (gain - 1.0) / abs(f[0][k]) for k in f[0]}
    return {"h": model.h, "formal_order": model.formal_order, "observed": observed,
            "error_at_h": error, "f": {k: [fr[k] for fr in f] for k in f[0]}}


def differences(model, point, output: str, levels: int = 5) -> list[float]:
    """f_r - f_2r of one output for r = 1, 2, 4, ... (`levels` refinements).

    Parameters
    ----------
    model : ode.PendulumCartODE or mbs.PendulumCartMBS
        Any model with `refine` and `outputs_at`.
    point : mapping
        Parameter name -> value.
    output : str
        One of the model's `outputs`.
    levels : int
        How many refinements (the finest is 2**(levels - 1)).

    Returns
    -------
    list of float
        levels - 1 differences; in the asymptotic range each is 2**p times the next.

    Example
    -------
    >>> differences(ode.model, {}, "rms_x", 3)  # doctest: +SKIP
    [4.01e-10, 1.27e-11]
    """
    f = [model.refine(2 ** i).outputs_at(point)[output] for i in range(levels)]
    return [a - b for a, b in zip(f, f[1:])]


def drift(model) -> dict:
    """Energy drift (largest |E - E(0)| / E(0)) without damping over the record, and for
    the MBS the joints' largest residuals.

    Parameters
    ----------
    model : ode.PendulumCartODE or mbs.PendulumCartMBS
        The model.

    Returns
    -------
    dict
        "energy", and for the MBS "pivot" (m), "pivot_t" (m/s), "rail", "rail_t".

    Example
    -------
    >>> drift(ode.model)["energy"] < 1e-7  # doctest: +SKIP
    True
    """
    if isinstance(model, ode.PendulumCartODE):
        E = invariants.energy_minimal(model.solve(UNDAMPED)[1], UNDAMPED)
        return {"energy": float(np.max(np.abs(E - E[0])) / E[0])}
    record = model.record(UNDAMPED)
    E = invariants.energy_redundant(record, UNDAMPED, mbs.CART_INERTIA)
    return {"energy": float(np.max(np.abs(E - E[0])) / E[0]),
            **invariants.joint_residuals(record, NOMINAL["l"])}


def runaway(model, t_end: float = 16.0) -> dict:
    """The pivot's velocity residual over a long undamped record: its largest in the first
    and in the last 4 s (m/s), their ratio, and the largest position residual (m).

    Parameters
    ----------
    model : mbs.PendulumCartMBS
        The multibody model (its record is lengthened to `t_end`).
    t_end : float
        The record's length (s).

    Returns
    -------
    dict
        "first_4s", "last_4s", "growth", "pivot", and "at_20s": "ok" or why a 20 s
        record fails.

    Example
    -------
    >>> runaway(SCHEMES["mbs_index3_rho1"])["growth"] > 1e3  # doctest: +SKIP
    True
    """
    record = replace(model, t_end=t_end).record(UNDAMPED)
    position, velocity = invariants.pivot_offsets(record, NOMINAL["l"])
    first = float(np.max(velocity[record.t <= 4.0]))
    last = float(np.max(velocity[record.t >= t_end - 4.0]))
    try:  # and on to 20 s
        replace(model, t_end=20.0)(UNDAMPED)
        at_20s = "ok"
    except mbs.SolveFailed as exc:
        at_20s = str(exc)
    return {"first_4s": first, "last_4s": last, "growth": last / first,
            "pivot": float(np.max(position)), "at_20s": at_20s}


def frequencies() -> dict:
    """The small-amplitude frequencies (rad/s): the closed form and each model's (Prony).

    Returns
    -------
    dict
        "closed_form" [omega_1, omega_2], and per model its measured pair.

    Example
    -------
    >>> frequencies()["closed_form"]  # doctest: +SKIP
    [3.7165273803423213, 9.731203066427845]
    """
    out = {"closed_form": list(linear.frequencies(SMALL))}
    for name, model in (("ode_rk45", ode.model), ("mbs_index2", mbs.model)):
        _, x, phi = model.motion(SMALL)
        out[name] = linear.frequencies_of(DT, x, phi).tolist()
    return out


def measure() -> dict:
    """Everything the docs quote, measured now.

    Returns
    -------
    dict
        versions, orders (at nominal, and at OFF_NOMINAL), differences_at (the ODE's phi_end
        refined four times at OFF_NOMINAL), drift, runaway (index 3 over 16 s), frequencies, agreement (the MBS against the ODE at
        nominal, relative, per output) and broken (each twin's relative difference on the
        default output).

    Example
    -------
    >>> sorted(measure())  # doctest: +SKIP
    ['agreement', 'broken', 'differences_at', 'drift', 'frequencies', 'orders', 'runaway', 'versions']
    """
    a, b = ode.model.outputs_at({}), mbs.model.outputs_at({})
    reference = a["rms_x"]
    return {
        "versions": {d: version(d) for d in ("exudyn", "scipy", "numpy")},
        "orders": {**{name: observed_orders(m) for name, m in SCHEMES.items()},
                   "ode_rk45_h/2": observed_orders(ode.model.refine(2)),
                   "ode_rk45_at": observed_orders(ode.model, OFF_NOMINAL),
                   "mbs_index2_at": observed_orders(mbs.model, OFF_NOMINAL)},
        "differences_at": {"point": OFF_NOMINAL,
                           "ode_rk45_phi_end": differences(ode.model, OFF_NOMINAL, "phi_end")},
        "drift": {"ode_rk45": drift(ode.model), "mbs_index2": drift(mbs.model),
                  "ode_centrifugal_sign": drift(broken.centrifugal_sign),
                  "mbs_index2_h/2": drift(mbs.model.refine(2)),
                  "mbs_index3_rho0.9": drift(SCHEMES["mbs_index3_rho0.9"]),
                  "mbs_index3_rho0.9_h/2": drift(SCHEMES["mbs_index3_rho0.9"].refine(2))},
        "runaway": {name: runaway(SCHEMES[name])
                    for name in ("mbs_index3_rho1", "mbs_index3_rho0.9")},
        "frequencies": frequencies(),
        "agreement": {k: abs(b[k] / a[k] - 1.0) for k in a},
        "broken": {"centrifugal_sign": broken.centrifugal_sign({})["rms_x"] / reference - 1.0,
                   "inertia_about_pivot":
                       broken.inertia_about_pivot({})["rms_x"] / reference - 1.0},
    }


def main() -> None:
    """Measure and write `FILE`.

    Example
    -------
    ``PYTHONPATH=examples python -m pendulum_cart.measure``
    """
    FILE.write_text(json.dumps(measure(), indent=2) + "\n", encoding="utf-8")
    print(f"wrote {FILE}")


if __name__ == "__main__":
    main()
