"""The linear limit in closed form: all six exponents 1, small-angle kinematics.

Then M x'' + C x' + K x = f(t) with the road entering through the tires. For
the sinusoidal road every state has a steady-state harmonic response at the
road frequency omega, obtained from one complex 4x4 solve (front and rear
inputs with their wheelbase delay).  This is the independent truth both
models are checked against in the linear limit.
"""

from __future__ import annotations

import cmath

import numpy as np

from firetruck_core import Drive, ParameterSet
from firetruck_core.parameters import EXPONENT_NAMES


def linearised(p: ParameterSet) -> ParameterSet:
    """The same truck with all six exponents set to 1."""
    return p.replace({n: 1.0 for n in EXPONENT_NAMES})


def matrices(p: ParameterSet) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M, C, K of the linear model in the coordinates (x_m, phi, x_f, x_r)."""
    a, b = p.a, p.b
    M = np.diag([p.m, p.J, p.m_f, p.m_r])

    def assemble(s_f, s_r, t_f, t_r):  # suspension and tire coefficients
        return np.array([
            [s_f + s_r, -a * s_f + b * s_r, -s_f, -s_r],
            [-a * s_f + b * s_r, a * a * s_f + b * b * s_r, a * s_f, -b * s_r],
            [-s_f, a * s_f, s_f + t_f, 0.0],
            [-s_r, -b * s_r, 0.0, s_r + t_r],
        ])

    K = assemble(p.k_fs, p.k_rs, p.k_ft, p.k_rt)
    C = assemble(p.c_fs, p.c_rs, p.c_ft, p.c_rt)
    return M, C, K


def _check_linear(p: ParameterSet) -> None:
    nonlinear = [n for n in EXPONENT_NAMES if p[n] != 1.0]
    if nonlinear:
        raise ValueError(f"closed form needs all exponents 1; not: {', '.join(nonlinear)}")


def road_amplitudes(p: ParameterSet) -> tuple[complex, complex]:
    """Complex amplitudes (U_f, U_r) of the sine road under the tires: u(t) = Im(U exp(i
    omega t)), the rear one delayed by T_d = L / v."""
    drive = Drive.of(p)
    return complex(p.A), p.A * cmath.exp(-1j * drive.omega * drive.delay)


def steady_state_amplitudes(p: ParameterSet) -> np.ndarray:
    """Complex amplitudes X of (x_m, phi, x_f, x_r): x(t) = Im(X exp(i omega t))."""
    _check_linear(p)
    omega = Drive.of(p).omega
    M, C, K = matrices(p)
    U_f, U_r = road_amplitudes(p)
    F = np.array([0.0, 0.0, (p.k_ft + 1j * omega * p.c_ft) * U_f,
                  (p.k_rt + 1j * omega * p.c_rt) * U_r])
    return np.linalg.solve(-omega ** 2 * M + 1j * omega * C + K, F)


def steady_state_tire_forces(p: ParameterSet) -> np.ndarray:
    """Complex amplitudes (F_tf, F_tr) of the dynamic tire forces in steady state (N, +
    = tension): F_t = (k_t + i omega c_t) (X_axle - U), the tire's spring and damper on
    its deflection x_axle - u, about static (for linear springs the same with gravity)."""
    omega = Drive.of(p).omega
    _, _, X_f, X_r = steady_state_amplitudes(p)
    U_f, U_r = road_amplitudes(p)
    return np.array([(p.k_ft + 1j * omega * p.c_ft) * (X_f - U_f),
                     (p.k_rt + 1j * omega * p.c_rt) * (X_r - U_r)])


def steady_state_suspension_deflections(p: ParameterSet) -> np.ndarray:
    """Complex amplitudes (D_sf, D_sr) of the suspension deflections from static in steady
    state (m): D_sf = X_m - X_f - a Phi, D_sr = X_m - X_r + b Phi (small-angle)."""
    X_m, Phi, X_f, X_r = steady_state_amplitudes(p)
    return np.array([X_m - X_f - p.a * Phi, X_m - X_r + p.b * Phi])


def steady_state_body_acceleration(p: ParameterSet) -> complex:
    """Complex amplitude of x_m'' in steady state: x_m''(t) = Im(Z exp(i omega t))."""
    return -Drive.of(p).omega ** 2 * steady_state_amplitudes(p)[0]


def slowest_decay_rate(p: ParameterSet) -> float:
    """Smallest |Re(eigenvalue)| of the linear model, 1/s: how fast the transient dies."""
    M, C, K = matrices(p)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((4, 4)), np.eye(4)], [-Minv @ K, -Minv @ C]])
    return float(np.min(np.abs(np.linalg.eigvals(A).real)))
