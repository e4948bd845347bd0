"""The stiff path: Radau IIA of order 5 compiled with numba, with the analytic Jacobian.

A port of scipy's `scipy.integrate._ivp.radau` (Hairer & Wanner, Solving ODEs II,
sec. IV.8): the three-stage collocation system solved by simplified Newton
iterations in the eigenbasis of the Butcher matrix (one real and one complex
LU per step size, of the Newton matrix reduced to the velocity block), the embedded third-order error estimate, the predictive
(Gustafsson) step-size controller, Jacobian reuse, and the cubic collocation
polynomial as dense output. It takes the same steps as scipy's Radau given the
same right-hand side, Jacobian and first step (tests compare the two).

Why Radau: with a linear core of width DELTA an exponent n < 1 gives the force
law a slope k DELTA**(n-1) (up to 1e14 N/m for the study's smallest exponents),
so the problem is extremely stiff wherever a deflection or rate crosses zero,
and an explicit method crawls. Radau IIA is L-stable and stiffly accurate.

The integrator is generic over a small set of compiled systems (numba cannot
cache a kernel that takes functions as arguments): the truck (`equations`), the
truck with its energy accumulators, and the one-degree-of-freedom oscillator
(`oscillator`) whose closed-form truths test the integrator itself.

The integration runs in chunks of simulated time so that the wall-clock budget
can be checked between chunks; the step budget is checked at every step, pro
rata of simulated time like `fast`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import equations, oscillator
from .fast import (DONE, NON_FINITE, RUNNING, STEP_BUDGET, STEP_TOO_SMALL, min_step,
                   over_budget, run_chunks)
from firetruck_core import SolverStats

TRUCK, TRUCK_ENERGY, OSCILLATOR = 0, 1, 2
N_STATES = {TRUCK: 8, TRUCK_ENERGY: 10, OSCILLATOR: 2}
# Each system is second order: y = [x (m positions), v = x' (m), quadratures], so the
# Newton matrix reduces to an m x m one (`_factor`, `_solve`).
N_POSITIONS = {TRUCK: 4, TRUCK_ENERGY: 4, OSCILLATOR: 1}

# Radau IIA 5 constants, as in scipy's radau.py.
S6 = 6 ** 0.5
C = np.array([(4 - S6) / 10, (4 + S6) / 10, 1.0])
E = np.array([-13 - 7 * S6, -13 + 7 * S6, -1.0]) / 3
MU_REAL = 3 + 3 ** (2 / 3) - 3 ** (1 / 3)
MU_COMPLEX = (3 + 0.5 * (3 ** (1 / 3) - 3 ** (2 / 3))) - 0.5j * (3 ** (5 / 6) + 3 ** (7 / 6))
T = np.array([
    [0.09443876248897524, -0.14125529502095421, 0.03002919410514742],
    [0.25021312296533332, 0.20412935229379994, -0.38294211275726192],
    [1.0, 1.0, 0.0]])
TI = np.array([
    [4.17871859155190428, 0.32768282076106237, 0.52337644549944951],
    [-4.17871859155190428, -0.32768282076106237, 0.47662355450055044],
    [0.50287263494578682, -2.57192694985560522, 0.59603920482822492]])
TI_COMPLEX = TI[1] + 1j * TI[2]
P = np.array([
    [13 / 3 + 7 * S6 / 3, -23 / 3 - 22 * S6 / 3, 10 / 3 + 5 * S6],
    [13 / 3 - 7 * S6 / 3, -23 / 3 + 22 * S6 / 3, 10 / 3 - 5 * S6],
    [1 / 3, -8 / 3, 10 / 3]])
NEWTON_MAXITER = 6
MIN_FACTOR, MAX_FACTOR = 0.2, 10.0
EPS = np.finfo(float).eps
STARTUP_GRACE = 0.1

# Scalars the kernel keeps between chunks (float and integer vectors).
W_T, W_T_OLD, W_H_ABS, W_H_ABS_OLD, W_ERR_OLD, W_H_LU = range(6)  # *_OLD < 0: none yet
# W_H_LU: the step size the current LU factors were made with
(I_STEPS, I_NFEV, I_NJEV, I_NLU, I_SAMPLE, I_STATUS, I_HAS_SOL, I_LU_VALID,
 I_CURRENT_JAC, I_NEWTON_FAILED, I_REJECTED) = range(11)


@njit(cache=True, _nrt=False)
def _rhs(system, t, y, q, out):
    if system == TRUCK:
        equations.rhs_into(t, y, q, out)
    elif system == TRUCK_ENERGY:
        equations.energy_rhs_into(t, y, q, out)
    else:
        oscillator.rhs_into(t, y, q, out)


@njit(cache=True, _nrt=False)
def _jac(system, t, y, q, J):
    if system == TRUCK:
        equations.jacobian_into(t, y, q, J)
    elif system == TRUCK_ENERGY:
        # The two accumulators (dissipated energy, road work) do not act back on the
        # motion: zero rows make the Newton matrix approximate for them only, and
        # the iteration still converges on these quadratures.
        J[:, :] = 0.0
        equations.jacobian_into(t, y[:8], q, J[:8, :8])
    else:
        oscillator.jacobian_into(t, y, q, J)


@njit(cache=True, _nrt=False)
def _lu_factor(A, piv):
    """In-place LU with partial pivoting (real or complex), as LAPACK getrf."""
    n = A.shape[0]
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
        if A[k, k] == 0.0:
            continue  # singular: the solve gives non-finite values, caught by the caller
        for i in range(k + 1, n):
            A[i, k] /= A[k, k]
            for j in range(k + 1, n):
                A[i, j] -= A[i, k] * A[k, j]


@njit(cache=True, _nrt=False)
def _lu_solve(LU, piv, b):
    """Solve with the factors of _lu_factor, in place on b."""
    n = LU.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(n):
        for j in range(i):
            b[i] -= LU[i, j] * b[j]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            b[i] -= LU[i, j] * b[j]
        b[i] /= LU[i, i]


@njit(cache=True, _nrt=False)
def _factor(J, m, h, LUr, pivr, LUc, pivc):
    """LU of the Newton matrices g I - J, g = MU_REAL/h and MU_COMPLEX/h, reduced to m x m.

    The systems are second order with quadratures: J = [[0, I, 0], [J_x, J_v, 0], [0, 0, 0]]
    (blocks of m, m and the rest), so g I - J is solved through its Schur complement
    S = g I - J_v - J_x / g (`_solve`): an m x m LU instead of one of the whole state,
    exact algebra (the eliminated block is g I).
    """
    g_real = MU_REAL / h
    g_complex = MU_COMPLEX / h
    for i in range(m):
        for j in range(m):
            LUr[i, j] = -J[m + i, m + j] - J[m + i, j] / g_real
            LUc[i, j] = -J[m + i, m + j] - J[m + i, j] / g_complex
        LUr[i, i] += g_real
        LUc[i, i] += g_complex
    _lu_factor(LUr, pivr)
    _lu_factor(LUc, pivc)


@njit(cache=True, _nrt=False)
def _solve(J, m, g, LU, piv, b, tmp):
    """b := (g I - J)^-1 b, with the LU of its Schur complement from `_factor` (made with
    this g): S v = b_v + J_x b_x / g, then x = (b_x + v) / g and the quadratures b / g."""
    for i in range(m):
        acc = b[m + i]
        for j in range(m):
            acc += J[m + i, j] * b[j] / g
        tmp[i] = acc
    _lu_solve(LU, piv, tmp)
    for i in range(m):
        b[i] = (b[i] + tmp[i]) / g
        b[m + i] = tmp[i]
    for i in range(2 * m, b.shape[0]):
        b[i] /= g


@njit(cache=True, _nrt=False)
def _newton(system, q, t, y, h, Z0, scale, tol, J, m, h_lu, LUr, pivr, LUc, pivc, Z, F, ytmp,
            W, dW, f_real, f_complex, t_real, t_complex, nfev):
    """Simplified Newton iterations on the collocation system (scipy's
    solve_collocation_system), with the LU factors made at step size h_lu. Z holds
    the result; F, ytmp, W, dW, f_real, f_complex, t_real and t_complex are scratch.
    Returns (converged, n_iter, rate, nfev)."""
    n = y.shape[0]
    M_real = MU_REAL / h
    M_complex = MU_COMPLEX / h
    for r in range(3):
        for i in range(n):
            Z[r, i] = Z0[r, i]
            W[r, i] = TI[r, 0] * Z0[0, i] + TI[r, 1] * Z0[1, i] + TI[r, 2] * Z0[2, i]
    dW_norm_old = -1.0
    rate = math.nan
    converged = False
    k = 0
    for k in range(NEWTON_MAXITER):
        finite = True
        for r in range(3):
            for i in range(n):
                ytmp[i] = y[i] + Z[r, i]
            _rhs(system, t + C[r] * h, ytmp, q, F[r])
            for i in range(n):
                if not math.isfinite(F[r, i]):
                    finite = False
        nfev += 3
        if not finite:
            break
        for i in range(n):
            f_real[i] = F[0, i] * TI[0, 0] + F[1, i] * TI[0, 1] + F[2, i] * TI[0, 2] - M_real * W[0, i]
            f_complex[i] = (F[0, i] * TI_COMPLEX[0] + F[1, i] * TI_COMPLEX[1] + F[2, i] * TI_COMPLEX[2]
                            - M_complex * (W[1, i] + 1j * W[2, i]))
        _solve(J, m, MU_REAL / h_lu, LUr, pivr, f_real, t_real)
        _solve(J, m, MU_COMPLEX / h_lu, LUc, pivc, f_complex, t_complex)
        acc = 0.0
        for i in range(n):
            dW[0, i] = f_real[i]
            dW[1, i] = f_complex[i].real
            dW[2, i] = f_complex[i].imag
            for r in range(3):
                acc += (dW[r, i] / scale[i]) ** 2
        dW_norm = math.sqrt(acc / (3 * n))
        if dW_norm_old >= 0.0:
            rate = dW_norm / dW_norm_old
            if rate >= 1.0 or rate ** (NEWTON_MAXITER - k) / (1.0 - rate) * dW_norm > tol:
                break
        for r in range(3):
            for i in range(n):
                W[r, i] += dW[r, i]
        for r in range(3):
            for i in range(n):
                Z[r, i] = T[r, 0] * W[0, i] + T[r, 1] * W[1, i] + T[r, 2] * W[2, i]
        if dW_norm == 0.0 or (dW_norm_old >= 0.0 and rate / (1.0 - rate) * dW_norm < tol):
            converged = True
            break
        dW_norm_old = dW_norm
    return converged, k + 1, rate, nfev


@njit(cache=True, _nrt=False)
def _norm(v, scale):
    """RMS of v / scale (scipy's norm of the scaled error)."""
    acc = 0.0
    for i in range(v.shape[0]):
        acc += (v[i] / scale[i]) ** 2
    return math.sqrt(acc / v.shape[0])


@njit(cache=True, _nrt=False)
def _collocation(Z, y_old, x, i):
    """Component i of a step's cubic collocation polynomial at x = (t - t_old)/h
    (scipy's RadauDenseOutput: y_old + (Z.T P) [x, x^2, x^3])."""
    Q0 = Z[0, i] * P[0, 0] + Z[1, i] * P[1, 0] + Z[2, i] * P[2, 0]
    Q1 = Z[0, i] * P[0, 1] + Z[1, i] * P[1, 1] + Z[2, i] * P[2, 1]
    Q2 = Z[0, i] * P[0, 2] + Z[1, i] * P[1, 2] + Z[2, i] * P[2, 2]
    return y_old[i] + x * (Q0 + x * (Q1 + x * Q2))


@njit(cache=True)
def _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old):
    """Step-size factor of the predictive controller (scipy's predict_factor)."""
    if error_norm_old < 0.0 or h_abs_old < 0.0 or error_norm == 0.0:
        multiplier = 1.0
    else:
        multiplier = h_abs / h_abs_old * (error_norm_old / error_norm) ** 0.25
    if error_norm == 0.0:
        return math.inf
    return min(1.0, multiplier) * error_norm ** -0.25


@njit(cache=True)
def radau_chunk(system, q, t_grid, t_stop, rtol, atol, max_steps,
                work, ints, y, f, y_old, Z, J, LUr, pivr, LUc, pivc, Y):
    """Advance from the state kept in the arrays to t_stop (or the grid's end),
    writing the dense output at the grid times passed into Y. Status in ints.

    The step budget is checked pro rata of simulated time with a grace of
    STARTUP_GRACE of the budget: the start from rest on a moving road excites
    fast modes on the stiff cores that cost up to about that in the first seconds.
    """
    n = y.shape[0]
    m = LUr.shape[0]
    n_grid = t_grid.shape[0]
    t_end = t_grid[n_grid - 1]
    newton_tol = max(10.0 * EPS / rtol, min(0.03, rtol ** 0.5))
    Z0 = np.empty((3, n))
    Znew = np.empty((3, n))
    F = np.empty((3, n))
    ytmp = np.empty(n)
    y_new = np.empty(n)
    scale = np.empty(n)
    err = np.empty(n)
    ZE = np.empty(n)
    W = np.empty((3, n))
    dW = np.empty((3, n))
    f_real = np.empty(n)
    f_complex = np.empty(n, dtype=np.complex128)
    t_real = np.empty(m)
    t_complex = np.empty(m, dtype=np.complex128)
    t = work[W_T]
    nfev = ints[I_NFEV]
    status = RUNNING
    while True:
        if t >= t_end:
            status = DONE
            break
        if t >= t_stop:
            break
        h_min = min_step(t)
        h_abs = work[W_H_ABS]
        h_abs_old = work[W_H_ABS_OLD]
        error_norm_old = work[W_ERR_OLD]
        if h_abs < h_min:
            h_abs = h_min
            h_abs_old = -1.0
            error_norm_old = -1.0
        rejected = False
        accepted = False
        while not accepted:
            if h_abs < h_min:
                status = STEP_TOO_SMALL
                break
            t_new = min(t + h_abs, t_end)
            h = t_new - t
            h_abs = abs(h)
            # Starting guess: the previous step's collocation polynomial, extrapolated.
            if ints[I_HAS_SOL]:
                h_old = t - work[W_T_OLD]
                for r in range(3):
                    x = (t + h * C[r] - work[W_T_OLD]) / h_old
                    for i in range(n):
                        Z0[r, i] = _collocation(Z, y_old, x, i) - y[i]
            else:
                Z0[:, :] = 0.0
            for i in range(n):
                scale[i] = atol + abs(y[i]) * rtol
            converged = False
            n_iter = 0
            rate = math.nan
            while not converged:
                if not ints[I_LU_VALID]:
                    _factor(J, m, h, LUr, pivr, LUc, pivc)
                    work[W_H_LU] = h
                    ints[I_NLU] += 2
                    ints[I_LU_VALID] = 1
                converged, n_iter, rate, nfev = _newton(
                    system, q, t, y, h, Z0, scale, newton_tol, J, m, work[W_H_LU], LUr, pivr,
                    LUc, pivc, Znew, F, ytmp, W, dW, f_real, f_complex, t_real, t_complex, nfev)
                if not converged:
                    if ints[I_CURRENT_JAC]:
                        break
                    _jac(system, t, y, q, J)
                    ints[I_NJEV] += 1
                    ints[I_CURRENT_JAC] = 1
                    ints[I_LU_VALID] = 0
            if not converged:
                h_abs *= 0.5
                ints[I_NEWTON_FAILED] += 1
                ints[I_LU_VALID] = 0
                continue
            for i in range(n):
                y_new[i] = y[i] + Znew[2, i]
                ZE[i] = (Znew[0, i] * E[0] + Znew[1, i] * E[1] + Znew[2, i] * E[2]) / h
                err[i] = f[i] + ZE[i]
            _solve(J, m, MU_REAL / work[W_H_LU], LUr, pivr, err, t_real)
            for i in range(n):
                scale[i] = atol + max(abs(y[i]), abs(y_new[i])) * rtol
            error_norm = _norm(err, scale)
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
            if rejected and error_norm > 1.0:
                for i in range(n):
                    ytmp[i] = y[i] + err[i]
                _rhs(system, t, ytmp, q, err)
                nfev += 1
                for i in range(n):
                    err[i] += ZE[i]
                _solve(J, m, MU_REAL / work[W_H_LU], LUr, pivr, err, t_real)
                error_norm = _norm(err, scale)
            if not math.isfinite(error_norm):
                status = NON_FINITE
                break
            if error_norm > 1.0:
                factor = _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old)
                h_abs *= max(MIN_FACTOR, safety * factor)
                ints[I_LU_VALID] = 0
                rejected = True
                ints[I_REJECTED] += 1
            else:
                accepted = True
        if status != RUNNING:
            break
        recompute_jac = n_iter > 2 and rate > 1e-3
        factor = min(MAX_FACTOR, safety * _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old))
        if not recompute_jac and factor < 1.2:
            factor = 1.0
        else:
            ints[I_LU_VALID] = 0
        _rhs(system, t_new, y_new, q, f)
        nfev += 1
        if recompute_jac:
            _jac(system, t_new, y_new, q, J)
            ints[I_NJEV] += 1
            ints[I_CURRENT_JAC] = 1
        else:
            ints[I_CURRENT_JAC] = 0
        work[W_H_ABS_OLD] = work[W_H_ABS]
        work[W_ERR_OLD] = error_norm
        work[W_H_ABS] = h_abs * factor
        work[W_T_OLD] = t
        for i in range(n):
            y_old[i] = y[i]
            y[i] = y_new[i]
            for r in range(3):
                Z[r, i] = Znew[r, i]
        ints[I_HAS_SOL] = 1
        t = t_new
        ints[I_STEPS] += 1
        # dense output: the collocation polynomial at the grid times in (t_old, t]
        k = ints[I_SAMPLE]
        while k < n_grid and t_grid[k] <= t:
            x = (t_grid[k] - work[W_T_OLD]) / h
            for i in range(n):
                Y[k, i] = _collocation(Z, y_old, x, i)
            k += 1
        ints[I_SAMPLE] = k
        for i in range(n):
            if not math.isfinite(y[i]):
                status = NON_FINITE
        if status == RUNNING and over_budget(ints[I_STEPS], max_steps, t, t_end, STARTUP_GRACE):
            status = STEP_BUDGET
        if status != RUNNING:
            break
    work[W_T] = t
    ints[I_NFEV] = nfev
    ints[I_STATUS] = status


def integrate(system: int, q: np.ndarray, t_grid: np.ndarray, y0: np.ndarray, rtol: float,
              atol: float, max_steps: int, max_wall_s: float, first_step: float = 1e-6,
              chunk_s: float = 5.0):
    """Solve `system` from y0 at t_grid[0] = 0 onto t_grid.

    Returns (states, stats, counts, reason): reason "" when ok; counts are the
    Jacobian evaluations and LU decompositions (scipy's njev, nlu), the steps
    halved after the Newton iteration failed, the steps rejected by the
    error estimate, and the steps taken in the first chunk (the start-up, where
    stiff cores cost most: up to 90 % of a run's steps in its first 2 s).
    """
    n = N_STATES[system]
    y = np.array(y0, dtype=np.float64)
    Y = np.zeros((t_grid.size, n))
    Y[0] = y
    f = np.empty(n)
    J = np.empty((n, n))
    _rhs(system, 0.0, y, q, f)
    _jac(system, 0.0, y, q, J)
    work = np.array([t_grid[0], 0.0, first_step, -1.0, -1.0, first_step])
    ints = np.zeros(11, dtype=np.int64)
    ints[[I_NFEV, I_NJEV, I_SAMPLE, I_CURRENT_JAC]] = 1
    ints[I_STATUS] = RUNNING
    m = N_POSITIONS[system]
    arrays = (y, f, np.empty(n), np.empty((3, n)), J, np.empty((m, m)), np.empty(m, np.int64),
              np.empty((m, m), np.complex128), np.empty(m, np.int64), Y)
    reason, wall_s, first_chunk_steps = run_chunks(
        lambda t_stop: radau_chunk(system, q, t_grid, t_stop, rtol, atol, max_steps, work, ints,
                                   *arrays),
        lambda: int(ints[I_STATUS]), lambda: work[W_T], lambda: int(ints[I_STEPS]), max_steps,
        max_wall_s, chunk_s, t_grid[0])
    stats = SolverStats(steps=int(ints[I_STEPS]), function_evaluations=int(ints[I_NFEV]),
                        wall_s=wall_s)
    counts = {"jacobian_evaluations": int(ints[I_NJEV]), "lu_decompositions": int(ints[I_NLU]),
              "newton_failures": int(ints[I_NEWTON_FAILED]), "rejected_steps": int(ints[I_REJECTED]),
              "first_chunk_steps": first_chunk_steps, "chunk_s": chunk_s}
    return Y, stats, counts, reason
