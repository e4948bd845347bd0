"""Natural frequencies, damping ratios and mode shapes of the multibody model, from Exudyn.

The truck of `truck.Truck` (the same system `simulate` runs, from `simulate.truck`) on a
flat road (A = 0), linearised by Exudyn at rest:

1. The equilibrium: with gravity every spring is evaluated at its static deflection
   (the gravity option of `truck`), so the state 0 should carry the weights. Exudyn's own
   residual (the ODE2 right-hand side of its static solver, weights included) is
   evaluated there, and Newton steps q += K^-1 r on the vertical coordinates (K from
   Exudyn) are taken until it is below EQUILIBRIUM_TOLERANCE of the weight (at the
   nominal point the state 0 already is: residual ~1e-11 N, no step).
   `SolveStatic` itself refuses this system: the body's horizontal coordinate has
   neither stiffness nor load, so its Jacobian is singular (measured; no constraint is
   added, the system stays the one that is simulated).
2. Frequencies and shapes: `ComputeODE2Eigenvalues` (undamped; returns omega**2 in
   (rad/s)**2, converted here to Hz) with the body's horizontal coordinate constrained
   (`constrainedCoordinates`; otherwise it is a zero-frequency rigid-body mode).
   numberOfEigenvalues is given: with constrained coordinates and the default 0,
   Exudyn 1.13.6 returns no eigenvectors.
3. Damping: `ComputeODE2Eigenvalues(computeComplexEigenvalues=True)` on the whole
   system (the horizontal coordinate's two zero eigenvalues have no vertical
   component and are left out; Exudyn 1.13.6 fails with constrained coordinates
   there); each mode's damping ratio is -Re(l)/|l| of the eigenvalue whose shape
   matches it (MAC). M, K, D are `ComputeLinearizedSystem`'s, reduced to the four
   vertical coordinates.

Coordinates: the body node's (x, y, phi) with y = x_m and phi the spec's pitch (a
counterclockwise phi lowers the front marker at local x = -a: D_sf = x_m - x_f -
a sin(phi)), the axles' Node1D coordinates = x_f, x_r (turned vertical, + up): the
spec's signs, no conversion.

Accuracy: Exudyn differentiates the user-function connectors numerically, by forward
differences with step relativeEpsilon * max(minimumCoordinateSize, |q|); at rest q = 0, so
the step is set through minimumCoordinateSize (`difference_step`): 5e-8 times the smallest
static deflection, within [1e-12, 1e-9] (1e-9, Exudyn's default at rest, in the linear
limit and wherever every deflection is above 2 cm, as at nominal). A power law's slope
from a forward difference is off by about |n - 1| h / (2 D0), relative: Exudyn's fixed
default fails where a deflection is small (s_fs = 0.3, D0 = 14 um: frequencies 3 % off at
1e-9, 4e-5 with the step of the rule); below about 1e-10 round-off grows instead (the
marker positions carry the wheelbase). Measured against the analytic model's exact
Jacobian at nominal under gravity: frequencies within 1e-8 relative, damping ratios within
9.5e-8 absolute, MAC 1 - 3e-16; over every vehicle parameter at 1, 5, 10, 20, 30, 50, 70,
100, 150 and 200 % of nominal (180 points where both models have a linearisation):
frequencies within 1.6e-7 and damping ratios within 5.6e-7 except at spring exponents
of 30 % and below (up to 9e-4 at 20 %, 0.48 at s_rt = 10 %: static deflections of
micrometres and less) and at damper exponents just above 1 (d = 1.1: damping ratios up
to 0.08 too large, since the slope of c |v|**d at v = 0 is 0 but its difference quotient
c h**(d-1) falls slowly; d = 1.54: 9e-6). Both kinds are flagged by the
returned step-doubling estimates (the modes again at step 2h; the change is the
truncation error's size): "frequency_error_estimate" was within a factor 4.4 of the
actual error wherever that exceeded 1e-7 (0.28 at s_rt = 10 %), and
"damping_error_estimate" 14x too small at d = 1.1 (c h**0.1 barely changes with h);
neither sees round-off (about 1e-7). "stiffness_asymmetry", max |K - K^T| / max |K|, sees
only the coupling terms' error (3e-9 at nominal).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import exudyn as exu
import numpy as np

from firetruck_core import G, ParameterSet, nominal, static_deflections
from firetruck_core.modes import (MODE_STATES, check_usable, compare_modes, damping_ratios, linearisation,
                                  mode_names, normalised)

from .simulate import truck

EQUILIBRIUM_TOLERANCE = 1e-9  # residual |r| relative to the weight (N) at an equilibrium
MAX_NEWTON_STEPS = 5
# Exudyn's forward-difference step at rest (m, rad; m/s, rad/s): STEP_PER_DEFLECTION times
# the smallest static deflection, within STEP_RANGE (see the module doc).
STEP_PER_DEFLECTION = 5e-8
STEP_RANGE = (1e-12, 1e-9)
RELATIVE_EPSILON = 1e-7  # Exudyn's default; the step is set through minimumCoordinateSize


def modes(params: ParameterSet | Mapping | None = None, *, gravity: bool = True,
          user_functions: str = "symbolic") -> dict:
    """Modes of the multibody model linearised at rest by Exudyn.

    Parameters
    ----------
    params : ParameterSet or mapping, optional
        The parameter point; a plain mapping changes those values of the nominal set;
        None: the nominal set. The road amplitude is ignored (flat road).
    gravity : bool, default True
        True: about the static equilibrium under gravity (any spring exponent); False:
        about zero deflection, only in the linear limit (spring exponents 1).
    user_functions : {"symbolic", "python"}, default "symbolic"
        The force laws' kind, as `mbs_model.Settings`.

    Returns
    -------
    dict
        The keys of `analytic_model.modes.modes`: "frequencies_hz" (ascending),
        "damping_ratios", "shapes" (over "states" x_m, phi, x_f, x_r, largest component
        +1), "names", "eigenvalues" (damped, complex, 1/s), "damped_mac",
        "linearisation", "states", "equilibrium_residual" (max |r| of Exudyn's residual,
        N and N m), "jacobian", "M", "K", "C" (4 x 4, numpy; C is Exudyn's D); and
        "frequency_error_estimate" (relative), "damping_error_estimate" (absolute): the
        change of the results when Exudyn's difference step is doubled (module doc);
        "stiffness_asymmetry" (max |K - K^T| / max |K|); "newton_steps" (steps taken
        to the equilibrium).

    Raises
    ------
    ValueError
        At a point without a linearisation, naming the parameters; also where Exudyn's
        stiffness matrix is not positive definite (spring exponents of a few percent of
        nominal: static deflections of 1e-10 m and less).

    Example
    -------
    >>> r = modes()  # nominal, under gravity
    >>> [round(f, 2) for f in r["frequencies_hz"]]
    [0.96, 1.46, 7.84, 8.72]
    """
    p = _parameter_set(params)
    label = linearisation(p, gravity)
    system = truck(user_functions, gravity=gravity)
    system.set_parameters(p.replace(A=0.0), gravity=gravity)
    step = difference_step(p, gravity)
    result, coarse, residual, steps = _linearise_twice(system, p, step)
    # forward differences: the error falls as the step, so the change from 2h is its size
    doubling = compare_modes(result, coarse)
    K = result["K"]
    result.update({
        "linearisation": label,
        "equilibrium_residual": residual,
        "jacobian": f"Exudyn numerical differentiation (forward differences, step {step:.3g})",
        "frequency_error_estimate": doubling["max_frequency_rel_diff"],
        "damping_error_estimate": doubling["max_damping_ratio_abs_diff"],
        "stiffness_asymmetry": float(np.max(np.abs(K - K.T)) / np.max(np.abs(K))),
        "newton_steps": steps,
    })
    return result


def _linearise_twice(system, p: ParameterSet, step: float):
    """The modes at the equilibrium with difference steps `step` and 2 `step`, the
    equilibrium residual and the Newton steps taken to it."""
    mbs = system.mbs
    body = mbs.GetNodeODE2Index(system.n_body)  # its coordinates x, y, phi
    vertical = [body + 1, body + 2, mbs.GetNodeODE2Index(system.n_front),
                mbs.GetNodeODE2Index(system.n_rear)]  # = x_m, phi, x_f, x_r
    try:
        mbs.Assemble()
        residual, steps = _to_equilibrium(mbs, _settings(step), vertical,
                                          EQUILIBRIUM_TOLERANCE * (p.m + p.m_f + p.m_r) * G)
        result = _linearised(mbs, _settings(step), vertical, p)
        coarse = _linearised(mbs, _settings(2.0 * step), vertical, p)
    finally:
        mbs.Assemble()  # the initial state back to the nodes' (rest) for the next run
    return result, coarse, residual, steps


def _settings(step: float) -> exu.SimulationSettings:
    """Simulation settings whose numerical differentiation takes `step` at rest."""
    settings = exu.SimulationSettings()
    differences = settings.staticSolver.newton.numericalDifferentiation
    # its step is relativeEpsilon * max(minimumCoordinateSize, |q|), and q = 0 at rest
    differences.relativeEpsilon = RELATIVE_EPSILON
    differences.minimumCoordinateSize = step / RELATIVE_EPSILON
    return settings


def _linearised(mbs, settings, vertical, p: ParameterSet) -> dict:
    """Exudyn's modes of the system at its initial state (the equilibrium)."""
    n = mbs.systemData.ODE2Size()
    others = [i for i in range(n) if i not in vertical]
    M, K, C = (A[np.ix_(vertical, vertical)] for A in mbs.ComputeLinearizedSystem(settings))
    check_usable(M, K, C)
    omega2, vectors = mbs.ComputeODE2Eigenvalues(
        settings, constrainedCoordinates=others, numberOfEigenvalues=len(vertical),
        useAbsoluteValues=False)
    eigenvalues, damped = mbs.ComputeODE2Eigenvalues(
        settings, computeComplexEigenvalues=True, useAbsoluteValues=False)
    if not np.all(omega2 > 0.0):
        raise ValueError(f"no usable linearisation at this point: Exudyn's stiffness "
                         f"matrix is not positive definite (omega^2 = {omega2}; static "
                         f"deflections {_deflections_text(p)})")
    check_usable(M, K, C, omega2)
    shapes = [normalised(vectors[vertical, i]) for i in range(len(vertical))]
    displacements = damped[:n]
    # the horizontal coordinate's eigenvectors have no vertical part: not a mode here
    keep = [j for j in range(displacements.shape[1])
            if np.linalg.norm(displacements[vertical, j])
            > 1e-6 * np.linalg.norm(displacements[:, j])]
    ratios, matched, macs = damping_ratios(shapes, eigenvalues[keep],
                                           displacements[np.ix_(vertical, keep)])
    return {
        "frequencies_hz": [math.sqrt(w2) / (2.0 * math.pi) for w2 in omega2],
        "damping_ratios": ratios,
        "shapes": [s.tolist() for s in shapes],
        "names": mode_names(shapes, np.diag(M), p.a, p.b),
        "eigenvalues": matched,
        "damped_mac": macs,
        "states": MODE_STATES,
        "M": M, "K": K, "C": C,
    }


def _deflections_text(p: ParameterSet) -> str:
    return ", ".join(f"{n} {D:.3g} m" for n, D in zip(("D_sf", "D_sr", "D_tf", "D_tr"),
                                                     static_deflections(p)))


def difference_step(p: ParameterSet, gravity: bool) -> float:
    """Exudyn's forward-difference step for the linearisation at rest (see the module doc).

    Parameters
    ----------
    p : ParameterSet
        The parameter point.
    gravity : bool
        Under gravity the step follows the smallest static deflection; in the linear limit
        (exact differences of linear laws) it is Exudyn's default at rest, 1e-9.

    Returns
    -------
    float
        The step, m (rad for the pitch; the same number for the rates).

    Example
    -------
    >>> difference_step(nominal(), gravity=True)
    1e-09
    """
    low, high = STEP_RANGE
    if not gravity:
        return high
    smallest = min(abs(D) for D in static_deflections(p))
    return min(high, max(low, STEP_PER_DEFLECTION * smallest))


def _to_equilibrium(mbs, settings, vertical, tolerance) -> tuple[float, int]:
    """Newton on Exudyn's residual until it is below `tolerance` (N); the state found is
    left as the system's initial state, where Exudyn's eigenvalue functions linearise.

    Returns (max |residual| there, steps taken)."""
    q = np.array(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial))
    for step in range(MAX_NEWTON_STEPS + 1):
        mbs.systemData.SetODE2Coordinates(q, configuration=exu.ConfigurationType.Initial)
        r = _residual(mbs, settings)[vertical]  # = -K dq near the equilibrium
        if np.max(np.abs(r)) <= tolerance:
            return float(np.max(np.abs(r))), step
        if not np.all(np.isfinite(r)):  # overflow at an extreme point: Newton cannot help
            break
        K = mbs.ComputeLinearizedSystem(settings)[1][np.ix_(vertical, vertical)]
        q[vertical] += np.linalg.solve(K, r)
    raise ValueError(f"no usable linearisation at this point: no static equilibrium after "
                     f"{step} Newton steps (residual {np.max(np.abs(r)):g} N)")


def _residual(mbs, settings) -> np.ndarray:
    """Exudyn's ODE2 right-hand side (forces and weights, N and N m) at the initial state."""
    solver = exu.MainSolverStatic()
    store = exu.solver.DeactivateWritingOfSolvers(settings)
    try:
        solver.InitializeSolver(mbs, settings)
        solver.ComputeODE2RHS(mbs)
        residual = np.array(solver.GetSystemResidual())[:mbs.systemData.ODE2Size()]
        solver.FinalizeSolver(mbs, settings)
    finally:
        exu.solver.RestoreSimulationSettings(settings, store)
    return residual


def _parameter_set(params) -> ParameterSet:
    if params is None:
        return nominal()
    if isinstance(params, ParameterSet):
        return params
    return nominal().replace(params)
