"""Natural frequencies, damping ratios and mode shapes of the reference ODE.

The ODE of `equations` linearised at rest on a flat road (A = 0), in the coordinates
(x_m, phi, x_f, x_r): with gravity about the static equilibrium (the state 0 of the
gravity option, every spring at its static deflection), without gravity about zero
deflection, which needs the linear limit (firetruck_core.modes.linearisation says which
points have which, and refuses the others).

The Jacobian is the model's own analytic one (`equations.jacobian_into`, checked against
finite differences of the right-hand side in tests/test_stiff.py), evaluated at the
equilibrium: its lower blocks are -M^-1 K and -M^-1 C, M = diag(m, J, m_f, m_r), so

- frequencies and shapes: the undamped problem K v = omega**2 M v (scipy's eigh);
- damping ratios: the eigenvalues l of the whole 8 x 8 Jacobian (the damped system),
  -Re(l) / |l| of the eigenvalue whose shape matches the mode (MAC).

At phi = 0 small-angle and exact kinematics have the same Jacobian (sin and cos enter
only through their slopes at 0, 1 and 0): either `kinematics` gives the same modes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.linalg import eigh

from firetruck_core import G, ParameterSet, nominal
from firetruck_core.modes import (MODE_STATES, check_usable, damping_ratios, linearisation,
                                  mode_names, normalised)

from . import equations

# The linearisation point must be an equilibrium: |M y''| there, relative to the weight
# (N) and the weight times the wheelbase (N m); measured ~1e-16 (round-off of the static
# deflections' inversion), a wrong equilibrium would be of order 1.
EQUILIBRIUM_TOLERANCE = 1e-9


def modes(params: ParameterSet | Mapping | None = None, *, gravity: bool = True,
          kinematics: str = "small-angle") -> dict:
    """Modes of the analytic model linearised at rest.

    Parameters
    ----------
    params : ParameterSet or mapping, optional
        The parameter point; a plain mapping changes those values of the nominal set;
        None: the nominal set. The road amplitude is ignored (the truck stands on a
        flat road).
    gravity : bool, default True
        True: linearise about the static equilibrium under gravity (any spring exponent);
        False: about zero deflection, only in the linear limit (spring exponents 1).
    kinematics : {"small-angle", "exact"}, default "small-angle"
        As `analytic_model.Settings`; the same modes either way at phi = 0.

    Returns
    -------
    dict
        "frequencies_hz" (undamped, ascending), "damping_ratios" (-Re(l)/|l| of each
        mode's damped eigenvalue l; NaN if overdamped), "shapes" (over "states", largest
        component +1), "names" (firetruck_core.modes.mode_names), "eigenvalues",
        "damped_mac", "linearisation", "states", "equilibrium_residual" (max |M y''| at
        rest, N and N m), "jacobian" (how it was obtained), "M", "K", "C" (4 x 4).

    Raises
    ------
    ValueError
        At a point without a linearisation, naming the parameters (gravity off and a
        spring exponent other than 1; a damper exponent below 1); also where the
        stiffness matrix is not positive definite in floating point (spring exponents
        of a few percent of nominal: static deflections of 1e-10 m and less, tangent
        stiffnesses beyond 1e13 N/m).

    Example
    -------
    >>> r = modes()  # nominal, under gravity
    >>> [round(f, 2) for f in r["frequencies_hz"]]
    [0.96, 1.46, 7.84, 8.72]
    """
    p = _parameter_set(params)
    label = linearisation(p, gravity)
    masses = np.array([p.m, p.J, p.m_f, p.m_r])
    q = equations.pack(p.replace(A=0.0), kinematics, gravity)
    residual = _rest_residual(p, q, masses)
    jac, M, K, C = _matrices(q, masses)
    check_usable(M, K, C)
    omega2, shapes = _undamped(K, M)
    check_usable(M, K, C, omega2)
    eigenvalues, damped = np.linalg.eig(jac)
    ratios, matched, macs = damping_ratios(shapes, eigenvalues, damped[:4])
    return {
        "frequencies_hz": [math.sqrt(w2) / (2.0 * math.pi) for w2 in omega2],
        "damping_ratios": ratios, "shapes": [s.tolist() for s in shapes],
        "names": mode_names(shapes, masses, p.a, p.b), "eigenvalues": matched,
        "damped_mac": macs, "linearisation": label, "states": MODE_STATES,
        "equilibrium_residual": residual,
        "jacobian": "analytic (analytic_model.equations.jacobian_into)",
        "M": M, "K": K, "C": C,
    }


def _rest_residual(p: ParameterSet, q, masses) -> float:
    """max |M y''| at rest (N, N m): zero where rest is the equilibrium (ValueError if
    not)."""
    with np.errstate(all="ignore"):  # an overflow is the residual's NaN or inf, refused
        residual = float(np.max(np.abs(masses * equations.rhs(0.0, np.zeros(8), q)[4:])))
    weight = (p.m + p.m_f + p.m_r) * G
    if not residual <= EQUILIBRIUM_TOLERANCE * max(weight * max(1.0, p.L), 1.0):
        # the static deflections do not carry the weight in floating point (e.g. s_fs = 1e300)
        raise ValueError(f"no usable linearisation at this point: the state of rest is not "
                         f"an equilibrium in floating point (residual {residual:g} N)")
    return residual


def _matrices(q, masses):
    """The Jacobian at rest and the mass, stiffness and damping matrices from it."""
    jac = np.empty((8, 8))
    equations.jacobian_into(0.0, np.zeros(8), q, jac)
    M = np.diag(masses)
    with np.errstate(all="ignore"):  # non-finite entries are refused by check_usable
        K = -M @ jac[4:, :4]
        C = -M @ jac[4:, 4:]
    K = 0.5 * (K + K.T)  # symmetric up to round-off of the divisions by the masses
    return jac, M, K, C


def _undamped(K, M):
    """omega^2 and the normalised shapes of K v = omega^2 M v (ValueError where K is not
    positive definite in floating point)."""
    omega2, vectors = eigh(K, M)
    if not np.all(omega2 > 0.0):  # tangent stiffnesses beyond ~1e13 N/m (deflections ~1e-10 m)
        raise ValueError(f"no usable linearisation at this point: the stiffness matrix is "
                         f"not positive definite in floating point (omega^2 = {omega2}; "
                         f"tangent stiffnesses {np.diag(K)})")
    return omega2, [normalised(vectors[:, i]) for i in range(4)]


def _parameter_set(params) -> ParameterSet:
    if params is None:
        return nominal()
    if isinstance(params, ParameterSet):
        return params
    return nominal().replace(params)
