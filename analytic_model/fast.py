"""The fast path of the reference model: DOP853 compiled with numba.

The same method as scipy's DOP853 (Dormand-Prince 8(5,3), Hairer's step-size
control, 7th-order dense output; coefficients read from scipy), run entirely in
compiled code on the compiled equations of `equations.py`. Each accepted step
evaluates its dense output at the output-grid times it passed. It is the
default backend of `simulate` (about 20x faster than driving scipy's solver
from Python) and gives the same RMS to the tolerance (tests compare the two).

The integration runs in chunks of simulated time so that the wall-clock budget
can be checked between chunks; the step budget is checked at every step.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dc

from . import equations
from firetruck_core import SolverStats

N_STAGES = _dc.N_STAGES  # 12
A = np.ascontiguousarray(_dc.A)
B = np.ascontiguousarray(_dc.B)
C = np.ascontiguousarray(_dc.C)
E3 = np.ascontiguousarray(_dc.E3)
E5 = np.ascontiguousarray(_dc.E5)
D = np.ascontiguousarray(_dc.D)

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
ERROR_EXPONENT = -1.0 / 8.0

# Kernel status codes
RUNNING, DONE, STEP_BUDGET, STEP_TOO_SMALL, NON_FINITE = 0, 1, 2, 3, 4
STARTUP_GRACE = 0.02  # of the step budget, beyond its pro-rata share (`over_budget`)


@njit(cache=True, inline="always")
def min_step(t):
    """The smallest step a kernel takes at t: ten units of t's round-off."""
    return 10.0 * abs(np.nextafter(t, np.inf) - t)


@njit(cache=True, inline="always")
def over_budget(steps, max_steps, t, t_end, grace):
    """The step budget, checked at every step, also pro rata of simulated time plus a
    grace (a share of the budget), so a run that crawls stops early instead of after
    the whole budget."""
    return t < t_end and (steps >= max_steps or steps > max_steps * (t / t_end + grace))


@njit(cache=True, inline="always")
def _stage(K, s, t, y, h, q, ytmp):
    for i in range(8):
        acc = 0.0
        for j in range(s):
            acc += A[s, j] * K[j, i]
        ytmp[i] = y[i] + h * acc
    equations.rhs_into(t + C[s] * h, ytmp, q, K[s])


# Rows of dop853_chunk's scratch array: 16 stages, 7 dense-output rows, y, f, y_new, ytmp.
SCRATCH_ROWS = 16 + 7 + 4


@njit(cache=True, _nrt=False)
def dop853_chunk(q, t_grid, t_stop, rtol, atol, max_steps, work, ints, Y, scratch):
    """Advance from the state in `work` to t_stop (or the end), filling Y at the grid times.

    work = [t, h_abs, y(8), f(8)]; ints = [steps, nfev, next sample, status]; scratch: a
    (SCRATCH_ROWS, 8) array the kernel works in (it allocates nothing, so it is compiled without
    numba's reference counting, which cost 12 % of a run in its array views).
    Returns nothing; status in ints[3].
    """
    K = scratch[:16]
    F = scratch[16:23]
    y, f, y_new, ytmp = scratch[23], scratch[24], scratch[25], scratch[26]
    for i in range(8):
        y[i] = work[2 + i]
        f[i] = work[10 + i]
    t = work[0]
    h_abs = work[1]
    steps, nfev, k = ints[0], ints[1], ints[2]
    n = t_grid.shape[0]
    t_end = t_grid[n - 1]
    status = RUNNING
    while status == RUNNING:
        if t >= t_end:
            status = DONE
            break
        if t >= t_stop:
            break
        h_min = min_step(t)
        if h_abs < h_min:
            h_abs = h_min
        rejected = False
        while True:
            if h_abs < h_min:
                status = STEP_TOO_SMALL
                break
            t_new = min(t + h_abs, t_end)
            h = t_new - t
            for i in range(8):
                K[0, i] = f[i]
            for s in range(1, N_STAGES):
                _stage(K, s, t, y, h, q, ytmp)
            for i in range(8):
                acc_i = 0.0
                for j in range(N_STAGES):
                    acc_i += B[j] * K[j, i]
                y_new[i] = y[i] + h * acc_i
            equations.rhs_into(t_new, y_new, q, K[N_STAGES])
            nfev += N_STAGES
            # error norm, as scipy's DOP853
            e5 = 0.0
            e3 = 0.0
            for i in range(8):
                scale = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                s5 = 0.0
                s3 = 0.0
                for j in range(N_STAGES + 1):
                    s5 += E5[j] * K[j, i]
                    s3 += E3[j] * K[j, i]
                e5 += (s5 / scale) ** 2
                e3 += (s3 / scale) ** 2
            if e5 == 0.0 and e3 == 0.0:
                err = 0.0
            else:
                err = h * e5 / math.sqrt((e5 + 0.01 * e3) * 8.0)
            if not math.isfinite(err):
                status = NON_FINITE
                break
            if err < 1.0:
                factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * err ** ERROR_EXPONENT)
            rejected = True
        if status != RUNNING:
            break
        steps += 1
        # dense output at the grid times in (t, t_new]
        if k < n and t_grid[k] <= t_new:
            for s in range(N_STAGES + 1, 16):
                _stage(K, s, t, y, h, q, ytmp)
            nfev += 3
            for i in range(8):
                dy = y_new[i] - y[i]
                F[0, i] = dy
                F[1, i] = h * K[0, i] - dy
                F[2, i] = 2.0 * dy - h * (K[N_STAGES, i] + K[0, i])
                for r in range(4):
                    s_ = 0.0
                    for j in range(16):
                        s_ += D[r, j] * K[j, i]
                    F[3 + r, i] = h * s_
            while k < n and t_grid[k] <= t_new:
                x = (t_grid[k] - t) / h
                for i in range(8):
                    v = 0.0
                    for r in range(6, -1, -1):
                        v += F[r, i]
                        if (6 - r) % 2 == 0:
                            v *= x
                        else:
                            v *= 1.0 - x
                    Y[k, i] = y[i] + v
                k += 1
        t = t_new
        for i in range(8):
            y[i] = y_new[i]
            f[i] = K[N_STAGES, i]
            if not math.isfinite(y[i]):
                status = NON_FINITE
        if status == RUNNING and over_budget(steps, max_steps, t, t_end, STARTUP_GRACE):
            status = STEP_BUDGET
    work[0] = t
    work[1] = h_abs
    for i in range(8):
        work[2 + i] = y[i]
        work[10 + i] = f[i]
    ints[0] = steps
    ints[1] = nfev
    ints[2] = k
    ints[3] = status


_REASONS = {STEP_BUDGET: "step budget exceeded: {steps} steps by t = {t:.6g} s "
                         "(budget {max_steps} steps, checked pro rata of simulated time)",
            STEP_TOO_SMALL: "step size collapsed below round-off at t = {t:.6g} s",
            NON_FINITE: "non-finite state or error estimate at t = {t:.6g} s"}


def run_chunks(advance, status, t_now, steps, max_steps: int, max_wall_s: float,
               chunk_s: float, t_start: float = 0.0):
    """Drive a kernel: `advance(t_stop)` for t_stop = t_start + chunk_s, + 2 chunk_s, ...
    while `status()` is RUNNING, checking the wall-clock budget between chunks.

    Returns (reason, wall_s, steps after the first chunk); reason "" when the kernel
    finished.
    """
    start = time.perf_counter()
    t_stop = t_start
    reason = ""
    first_chunk_steps = -1
    while status() == RUNNING:
        t_stop += chunk_s
        advance(t_stop)
        if first_chunk_steps < 0:
            first_chunk_steps = steps()
        if status() == RUNNING and time.perf_counter() - start > max_wall_s:
            reason = f"wall-time budget exceeded: {max_wall_s:g} s by t = {t_now():.6g} s"
            break
    if status() in _REASONS:
        reason = _REASONS[status()].format(steps=steps(), t=t_now(), max_steps=max_steps)
    return reason, time.perf_counter() - start, first_chunk_steps


def integrate_compiled(q: np.ndarray, t_grid: np.ndarray, rtol: float, atol: float,
                       max_steps: int, max_wall_s: float, chunk_s: float = 5.0):
    """Solve onto t_grid from rest. Returns (states, stats, reason); reason "" when ok."""
    Y = np.zeros((t_grid.size, 8))
    work = np.zeros(18)
    work[1] = 1e-6  # first step; the controller grows it within a few steps
    work[10:18] = equations.rhs(0.0, work[2:10], q)
    ints = np.array([0, 1, 1, RUNNING], dtype=np.int64)
    scratch = np.empty((SCRATCH_ROWS, 8))
    reason, wall_s, _ = run_chunks(
        lambda t_stop: dop853_chunk(q, t_grid, t_stop, rtol, atol, max_steps, work, ints, Y,
                                    scratch),
        lambda: int(ints[3]), lambda: work[0], lambda: int(ints[0]), max_steps, max_wall_s,
        chunk_s)
    stats = SolverStats(steps=int(ints[0]), function_evaluations=int(ints[1]), wall_s=wall_s)
    return Y, stats, reason
