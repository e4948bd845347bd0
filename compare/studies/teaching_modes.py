"""Equivalent-linear damping of the truck's modes at the study's amplitude.

At rest the power-law dampers c sgn(v) |v|**d (d = 2.2) have zero slope, so the modes
linearised under gravity are damped by the tires alone (docs/modes.md). A damper swinging
with velocity amplitude V dissipates per cycle what a linear one of

    c_eq = c V**(d - 1) (1/pi) * integral over 0..2 pi of |cos theta|**(d + 1)

dissipates (the equal-energy rule). With V read from the nominal run (the study's road,
sqrt(2) times the RMS of each suspension's deflection rate) and the dampers replaced by
c_eq (d = 1), `compare.modes` gives damping ratios a student can compare with the response.
Written to docs/modes/equivalent-linear.json by the teaching command.
"""

from __future__ import annotations

import math

import numpy as np


def equal_energy_factor(d: float) -> float:
    """(1/pi) * integral_0^{2 pi} |cos|**(d + 1): c_eq = c V**(d-1) times this.

    Parameters
    ----------
    d : float
        The damper exponent.

    Returns
    -------
    float

    Example
    -------
    >>> round(equal_energy_factor(1.0), 12)   # a linear damper is its own equivalent
    1.0
    """
    from scipy.integrate import quad

    return quad(lambda th: abs(math.cos(th)) ** (d + 1), 0.0, 2 * math.pi, limit=200)[0] / math.pi


def equivalent_linear() -> dict:
    """The modes under gravity with the nominal dampers and with their equivalent-linear
    replacements at the nominal run's amplitude; damped frequencies beside undamped.

    Returns
    -------
    dict
        ``{"velocity_amplitude": {...}, "c_eq": {...}, "nominal": MODES,
        "equivalent_linear": MODES}``, MODES: names, frequencies_hz, damping_ratios,
        damped_frequencies_hz.

    Example
    -------
    >>> equivalent_linear()["equivalent_linear"]["damping_ratios"]   # doctest: +SKIP
    """
    import compare

    p = compare.parameters()
    run = compare.simulate("analytic")
    rates = run.deflections()
    sides = {"front": ("D_sf_dot", "fs"), "rear": ("D_sr_dot", "rs")}
    amplitude = {side: math.sqrt(2) * float(np.sqrt(np.mean(rates[rate] ** 2)))
                 for side, (rate, _) in sides.items()}
    c_eq = {side: p[f"c_{k}"] * amplitude[side] ** (p[f"d_{k}"] - 1)
            * equal_energy_factor(p[f"d_{k}"]) for side, (_, k) in sides.items()}
    linear = {"c_fs": c_eq["front"], "d_fs": 1.0, "c_rs": c_eq["rear"], "d_rs": 1.0}
    return {"velocity_amplitude_m_s": amplitude, "c_eq": c_eq,
            "nominal": _modes(compare.modes("analytic", gravity=True)["analytic"]),
            "equivalent_linear": _modes(compare.modes("analytic", linear,
                                                      gravity=True)["analytic"])}


def _modes(m: dict) -> dict:
    zeta = np.asarray(m["damping_ratios"])
    f = np.asarray(m["frequencies_hz"])
    return {"names": list(m["names"]), "frequencies_hz": f.tolist(),
            "damping_ratios": zeta.tolist(),
            "damped_frequencies_hz": (f * np.sqrt(np.clip(1 - zeta ** 2, 0, None))).tolist()}
