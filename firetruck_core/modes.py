"""What the modal analyses of both trucks share: where a linearisation exists, shapes, MAC.

Both models linearise the truck at rest on a flat road, in the coordinates MODE_STATES
(spec section 1), and each computes its own mass, stiffness and damping matrices and
eigenvalues (`analytic_model.modes`, `mbs_model.modes`). This module holds only what is
the same for both: the rule saying at which points the linearisation is defined, the
normalisation of a mode shape, the modal assurance criterion (MAC), the pairing of
damped eigenvalues with undamped shapes, the names of the modes and `compare_modes`.

Where a linearisation exists. The power laws k sgn(D) |D|**n have no finite, nonzero
tangent stiffness at D = 0 unless n = 1 (n > 1: zero, n < 1: infinite), so

- "static equilibrium under gravity": every spring carries its share of the weight
  (`firetruck_core.statics`), D = D0 != 0, tangent stiffness k n |D0|**(n-1), any
  spring exponent;
- "linear limit": no gravity, all four spring exponents 1, D = 0, tangent stiffness k.

The dampers c sgn(v) |v|**d act on the deflection rate, which is 0 at rest with or
without gravity: tangent damping c for d = 1, 0 for d > 1 (the nominal 2.2: the shock
absorbers add no damping to small oscillations, only the tires' linear damping is left),
infinite for d < 1 (no linearisation).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

from .parameters import ParameterSet

MODE_STATES = ("x_m", "phi", "x_f", "x_r")  # the coordinates of every shape, in this order
GRAVITY = "static equilibrium under gravity"
LINEAR_LIMIT = "linear limit"
LINEARISATIONS = (GRAVITY, LINEAR_LIMIT)
SPRING_EXPONENTS = ("s_fs", "s_rs", "s_ft", "s_rt")
DAMPER_EXPONENTS = ("d_fs", "d_rs")
MODE_NAMES = ("body bounce", "body pitch", "front axle hop", "rear axle hop")  # mode_names
OSCILLATORY = 1e-9  # Im(l) / |l| above this: an oscillatory (underdamped) eigenvalue


def linearisation(p: ParameterSet, gravity: bool) -> str:
    """Which linearisation the truck has at rest, or a ValueError saying why none.

    Parameters
    ----------
    p : ParameterSet
        The parameter point.
    gravity : bool
        True: about the static equilibrium under gravity; False: about zero deflection,
        which needs the linear limit (all spring exponents 1).

    Returns
    -------
    str
        GRAVITY ("static equilibrium under gravity") or LINEAR_LIMIT ("linear limit").

    Raises
    ------
    ValueError
        Naming the parameters: without gravity a spring exponent other than 1 (zero or
        infinite tangent stiffness at zero deflection); with or without gravity a damper
        exponent below 1 (infinite tangent damping at rest).

    Example
    -------
    >>> from firetruck_core import nominal
    >>> linearisation(nominal(), gravity=True)
    'static equilibrium under gravity'
    """
    reasons = []
    if not gravity:
        springs = [f"{n} = {p[n]:g}" for n in SPRING_EXPONENTS if p[n] != 1.0]
        if springs:
            reasons.append(f"without gravity every spring is at zero deflection, where an "
                           f"exponent other than 1 has zero (> 1) or infinite (< 1) tangent "
                           f"stiffness: {', '.join(springs)} (set them to 1 for the linear "
                           f"limit, or linearise under gravity)")
    dampers = [f"{n} = {p[n]:g}" for n in DAMPER_EXPONENTS if p[n] < 1.0]
    if dampers:
        reasons.append(f"a damper exponent below 1 has infinite tangent damping at rest: "
                       f"{', '.join(dampers)}")
    if reasons:
        raise ValueError("no linearisation at this point: " + "; ".join(reasons))
    return GRAVITY if gravity else LINEAR_LIMIT


# The undamped eigenproblem K v = omega^2 M v is solved to an absolute error of about
# eps * max(omega^2), so the smallest omega^2 is known to eps * CONDITION relative: beyond
# MAX_CONDITION (1e10: ~2e-6) the lower modes are round-off, as at s_rt = 0.01 under gravity
# (a static deflection of 1e-200 m, tangent stiffness ~1e130 N/m, "2.4e62 Hz").
MAX_CONDITION = 1e10
# `compare_modes` of two models of one truck agree within these (measured: MAC 1 - 3e-16 and
# 1e-8 nominal, 4.2e-5 at s_fs = 0.3 where Exudyn's differences are least accurate).
AGREEMENT_MIN_MAC = 0.99
AGREEMENT_MAX_FREQUENCY_REL_DIFF = 1e-3


def check_usable(M, K, C, omega2=None) -> None:
    """A ValueError ("no usable linearisation at this point: ...") where the matrices of a
    linearisation are not finite (overflow at an extreme point, e.g. b = 1e300), or where
    the undamped eigenvalues `omega2` are too ill-conditioned to trust (MAX_CONDITION).

    Parameters
    ----------
    M, K, C : array_like
        The mass, stiffness and damping matrices (4 x 4).
    omega2 : array_like, optional
        The undamped eigenvalues omega^2 (1/s^2), all > 0.

    Example
    -------
    >>> import numpy as np
    >>> check_usable(np.eye(2), np.diag([1.0, 4.0]), np.zeros((2, 2)), [1.0, 4.0])
    """
    for name, A in (("mass", M), ("stiffness", K), ("damping", C)):
        if not np.all(np.isfinite(A)):
            raise ValueError(f"no usable linearisation at this point: the {name} matrix "
                             "is not finite in floating point (a parameter too large?)")
    if omega2 is not None:
        condition = float(np.max(omega2) / np.min(omega2))
        if not condition <= MAX_CONDITION:
            raise ValueError(
                f"no usable linearisation at this point: the frequencies span a factor "
                f"{math.sqrt(condition):.3g} (omega^2 ratio {condition:.3g} > "
                f"{MAX_CONDITION:.0e}), so the lower modes are round-off (a spring exponent "
                "far from 1 under gravity gives a static deflection near 0 and a tangent "
                "stiffness near infinity)")


def agree(comparison: Mapping) -> bool:
    """Whether `compare_modes`'s result says two models' modes agree: every pair's MAC at
    least AGREEMENT_MIN_MAC and every frequency within AGREEMENT_MAX_FREQUENCY_REL_DIFF.

    Example
    -------
    >>> agree({"min_mac": 1.0, "max_frequency_rel_diff": 1e-8})
    True
    """
    return (comparison["min_mac"] >= AGREEMENT_MIN_MAC
            and comparison["max_frequency_rel_diff"] <= AGREEMENT_MAX_FREQUENCY_REL_DIFF)


def normalised(shape: Sequence[float]) -> np.ndarray:
    """A real mode shape scaled so that its largest component (by magnitude) is +1.

    Parameters
    ----------
    shape : sequence of float
        The shape in any scaling (components in m and rad, as MODE_STATES).

    Returns
    -------
    numpy.ndarray
        The same shape, largest |component| = 1 and that component positive.

    Example
    -------
    >>> normalised([0.5, -2.0, 1.0, 0.0]).tolist()
    [-0.25, 1.0, -0.5, -0.0]
    """
    v = np.asarray(shape, dtype=float)
    return v / v[np.argmax(np.abs(v))]


def mac(u: Sequence, v: Sequence) -> float:
    """Modal assurance criterion |u^H v|**2 / ((u^H u)(v^H v)) of two shapes, in [0, 1].

    1 for the same shape in any (complex) scaling, 0 for orthogonal ones; computed on the
    components as given (m and rad), unweighted.

    Parameters
    ----------
    u, v : sequence of float or complex
        Two shapes of the same length.

    Returns
    -------
    float
        The MAC.

    Example
    -------
    >>> mac([1.0, 2.0], [-2.0, -4.0])
    1.0
    """
    u = np.asarray(u)
    v = np.asarray(v)
    return float(abs(np.vdot(u, v)) ** 2 / (np.vdot(u, u).real * np.vdot(v, v).real))


def mac_matrix(a: Sequence[Sequence], b: Sequence[Sequence]) -> np.ndarray:
    """MAC of every shape of `a` (rows) with every shape of `b` (columns).

    Parameters
    ----------
    a, b : sequences of shapes
        Each shape a sequence of the same length.

    Returns
    -------
    numpy.ndarray
        Shape (len(a), len(b)).

    Example
    -------
    >>> mac_matrix([[1, 0], [0, 1]], [[0, 2]]).tolist()
    [[0.0], [1.0]]
    """
    return np.array([[mac(u, v) for v in b] for u in a])


def damping_ratios(shapes: Sequence[Sequence[float]], eigenvalues: Sequence[complex],
                   vectors: np.ndarray) -> tuple[list[float], list[complex], list[float]]:
    """The damping ratio -Re(l)/|l| of each undamped mode, from the damped system's eigenvalues.

    Each undamped shape is paired with the oscillatory damped eigenvalue (Im(l) > 0) whose
    eigenvector's displacement part matches it best by MAC (one eigenvalue per mode,
    the pairing that maximises the total MAC). A mode without an oscillatory eigenvalue
    left (overdamped) gets NaN.

    Parameters
    ----------
    shapes : sequence of real shapes
        The undamped mode shapes, length n each.
    eigenvalues : sequence of complex
        The damped system's eigenvalues (2n of them, or more with extra coordinates).
    vectors : numpy.ndarray
        Their eigenvectors' displacement parts as columns, in the shapes' coordinates
        (extra coordinates removed), shape (n, len(eigenvalues)).

    Returns
    -------
    (ratios, matched, macs) : (list of float, list of complex, list of float)
        Per mode: damping ratio, the damped eigenvalue paired with it (NaN if none), the
        MAC of the pairing (0 if none).

    Example
    -------
    >>> l = [-1 + 10j, -1 - 10j]
    >>> damping_ratios([[1.0]], l, np.ones((1, 2)))[0]  # doctest: +ELLIPSIS
    [0.0995...]
    """
    eigenvalues = np.asarray(eigenvalues, dtype=complex)
    candidates = [j for j, l in enumerate(eigenvalues)
                  if l.imag > OSCILLATORY * abs(l)]
    ratios = [math.nan] * len(shapes)
    matched = [complex(math.nan, math.nan)] * len(shapes)
    macs = [0.0] * len(shapes)
    if candidates:
        table = mac_matrix(shapes, [vectors[:, j] for j in candidates])
        rows, cols = linear_sum_assignment(-table)
        for i, c in zip(rows, cols):
            l = complex(eigenvalues[candidates[c]])
            ratios[i] = -l.real / abs(l)
            matched[i] = l
            macs[i] = float(table[i, c])
    return ratios, matched, macs


def kinetic_energy_fractions(shape: Sequence[float], masses: Sequence[float]) -> np.ndarray:
    """Share of each coordinate in a mode's kinetic energy, M_jj v_j**2 / sum (M diagonal).

    Parameters
    ----------
    shape : sequence of float
        A mode shape in MODE_STATES.
    masses : sequence of float
        The diagonal of the mass matrix (m, J, m_f, m_r).

    Returns
    -------
    numpy.ndarray
        The four fractions, summing to 1.

    Example
    -------
    >>> kinetic_energy_fractions([1.0, 0.0, 1.0, 0.0], [3.0, 1.0, 1.0, 1.0]).tolist()
    [0.75, 0.0, 0.25, 0.0]
    """
    e = np.asarray(masses, dtype=float) * np.asarray(shape, dtype=float) ** 2
    return e / e.sum()


def mode_names(shapes: Sequence[Sequence[float]], masses: Sequence[float], a: float,
               b: float) -> list[str]:
    """Each mode's name from its shape: body bounce or pitch, front or rear axle hop.

    A mode with most of its kinetic energy in the body (x_m and phi) is a body mode:
    "body bounce" when the body's suspension points (heights x_m - a phi at the front,
    x_m + b phi at the rear) move in phase, i.e. its oscillation centre lies outside the
    wheelbase, "body pitch" when they move in opposite directions (centre inside the
    wheelbase): the usual ride-dynamics convention (Olley's bounce and pitch centres). A
    mode with most of its kinetic energy in the axles is "front axle hop" or "rear axle
    hop" after the axle with the larger share. Where bounce and pitch are strongly
    coupled (the nominal truck: about 58 % / 41 % of the body modes' energy in heave /
    pitch), the kinetic energy alone would name them the other way round; the
    shape's centre is the criterion here.

    Parameters
    ----------
    shapes : sequence of shapes
        Mode shapes in MODE_STATES.
    masses : sequence of float
        The diagonal of the mass matrix (m, J, m_f, m_r).
    a, b : float
        Front and rear axle distances from the centre of mass (m).

    Returns
    -------
    list of str
        One name per shape.

    Example
    -------
    >>> mode_names([[1.0, 0.0, 0.01, 0.01], [0.0, 1.0, 0.01, 0.01], [0.0, 0.0, 1.0, 0.1]],
    ...            [7200.0, 28600.0, 310.0, 740.0], 3.5, 0.6)
    ['body bounce', 'body pitch', 'front axle hop']
    """
    names = []
    for shape in shapes:
        x_m, phi, _, _ = shape
        e = kinetic_energy_fractions(shape, masses)
        if e[0] + e[1] >= e[2] + e[3]:
            in_phase = (x_m - a * phi) * (x_m + b * phi) > 0.0
            names.append("body bounce" if in_phase else "body pitch")
        else:
            names.append("front axle hop" if e[2] >= e[3] else "rear axle hop")
    return names


def compare_modes(a: Mapping, b: Mapping) -> dict:
    """Pair the modes of two modal results by shape (MAC) and compare them.

    Model-agnostic: reads only "frequencies_hz", "damping_ratios" and "shapes" (same
    coordinates in both). Each mode of `a` is paired with one of `b` so that the total
    MAC is largest (not by order: two close modes may swap order between models).

    Parameters
    ----------
    a, b : mapping
        Results of e.g. `analytic_model.modes.modes` and `mbs_model.modes.modes`.

    Returns
    -------
    dict
        "pairs": per mode of `a` in its order, a dict with "a", "b" (the indices),
        "mac", "frequency_a_hz", "frequency_b_hz", "frequency_rel_diff"
        (|f_b - f_a| / f_a), "damping_ratio_a", "damping_ratio_b",
        "damping_ratio_abs_diff" (NaN where only one is NaN, 0 where both are); and
        "order_agrees" (every mode paired with the one of the same index), "min_mac",
        "max_frequency_rel_diff", "max_damping_ratio_abs_diff", and "agree" (`agree`: MAC
        and frequencies within the AGREEMENT_ tolerances).

    Example
    -------
    >>> r = {"frequencies_hz": [1.0, 2.0], "damping_ratios": [0.1, 0.0],
    ...      "shapes": [[1.0, 0.0], [0.0, 1.0]]}
    >>> compare_modes(r, r)["min_mac"]
    1.0
    """
    table = mac_matrix(a["shapes"], b["shapes"])
    rows, cols = linear_sum_assignment(-table)
    pairs = []
    for i, j in zip(rows, cols):
        fa, fb = a["frequencies_hz"][i], b["frequencies_hz"][j]
        za, zb = a["damping_ratios"][i], b["damping_ratios"][j]
        both_overdamped = math.isnan(za) and math.isnan(zb)  # NaN: no oscillatory eigenvalue
        pairs.append({"a": int(i), "b": int(j), "mac": float(table[i, j]),
                      "frequency_a_hz": fa, "frequency_b_hz": fb,
                      "frequency_rel_diff": abs(fb - fa) / abs(fa),
                      "damping_ratio_a": za, "damping_ratio_b": zb,
                      "damping_ratio_abs_diff": 0.0 if both_overdamped else abs(zb - za)})
    out = {"pairs": pairs,
           "order_agrees": all(p["a"] == p["b"] for p in pairs),
           "min_mac": min(p["mac"] for p in pairs),
           "max_frequency_rel_diff": max(p["frequency_rel_diff"] for p in pairs),
           "max_damping_ratio_abs_diff": float(np.max([p["damping_ratio_abs_diff"]
                                                       for p in pairs]))}
    return {**out, "agree": agree(out)}
