"""Force laws and equations of motion of the half-vehicle (spec sections 1-4).

State vector y = [x_m, phi, x_f, x_r, x_m', phi', x_f', x_r'].

The functions are compiled with numba (scalar code, no allocation in the
right-hand side) so that scipy's integrators, the energy check, the fast
explicit integrator and the stiff path (with the analytic Jacobian
`jacobian_into`) all evaluate the very same equations.  Parameters travel as one
float64 vector built by `pack()`; its layout is the `P_*` indices below.

Kinematics
  small-angle (the paper's):  D_sf = x_m - x_f - a*phi, moment a*F_sf
  exact (rigid body, forces vertical, what a body-fixed marker gives):
                              D_sf = x_m - x_f - a*sin(phi), moment a*cos(phi)*F_sf
Gravity with static pre-load (option): the reference configuration is the truck
at rest, level, on a flat road under gravity; each spring carries its static
share of the weight, so its force is evaluated at D0 + D with D0 < 0.

Road: the spec's sine from A, omega and T_d, or a sampled profile (firetruck_core.road:
a measured or ISO 8608 road) as the C2 cubic pieces of its spline, appended to the
packed vector after N_PACKED; the front wheel is at s = v t, the rear at s = v t - L.

Linear core (option, a stated regularisation, off by default): an exponent
below 1 makes the force law's slope infinite at zero, and explicit integrators
crawl through every zero crossing. With `linear_core` = delta > 0, each such law
is replaced inside |x| < delta by the straight line through the origin that
meets it at |x| = delta (continuous force, finite slope k*delta**(n-1)). The
same delta applies to deflections (m) and deflection rates (m/s). Laws with
exponent >= 1 are untouched.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from firetruck_core import G, KINEMATICS, REAR_ROAD, Drive, ParameterSet, static_deflections
from firetruck_core.road import ProfileRoad, SineRoad

# Layout of the packed parameter vector.
(P_M, P_J, P_MF, P_MR, P_KFS, P_KRS, P_KFT, P_KRT, P_CFS, P_CRS, P_CFT, P_CRT,
 P_A_ARM, P_B_ARM, P_SFS, P_SRS, P_DFS, P_DRS, P_SFT, P_SRT,
 P_AMP, P_OMEGA, P_TD, P_EXACT, P_G, P_D0SF, P_D0SR, P_D0TF, P_D0TR, P_REAR_DELAYED,
 P_CORE, P_PROFILE, P_SPEED, P_WHEELBASE, P_PROFILE_START, P_PROFILE_DS,
 P_PROFILE_N, P_SIN_WTD, P_COS_WTD) = range(39)
N_PACKED = 39  # the profile's coefficients follow, 4 per interval (ascending powers)


def pack(p: ParameterSet, kinematics: str = "small-angle", gravity: bool = False,
         rear_road: str = "as-written", linear_core: float = 0.0,
         road: SineRoad | ProfileRoad | None = None) -> np.ndarray:
    """The float64 parameter vector the compiled equations read (road: default the sine)."""
    if not (math.isfinite(linear_core) and 0.0 <= linear_core <= 1e-2):
        raise ValueError(f"linear_core {linear_core!r} must be finite and in [0, 0.01] (m, m/s)")
    if kinematics not in KINEMATICS:
        raise ValueError(f"kinematics {kinematics!r} is not one of {', '.join(KINEMATICS)}")
    if rear_road not in REAR_ROAD:
        raise ValueError(f"rear_road {rear_road!r} is not one of {', '.join(REAR_ROAD)}")
    profile = road if isinstance(road, ProfileRoad) else None
    q = np.zeros(N_PACKED + (profile.coefficients.size if profile else 0))
    q[:20] = [p[n] for n in ("m", "J", "m_f", "m_r", "k_fs", "k_rs", "k_ft", "k_rt",
                             "c_fs", "c_rs", "c_ft", "c_rt", "a", "b",
                             "s_fs", "s_rs", "d_fs", "d_rs", "s_ft", "s_rt")]
    drive = Drive.of(p, rear_road, road)
    q[P_TD] = drive.delay
    q[P_SPEED] = drive.speed
    q[P_WHEELBASE] = drive.wheelbase
    if profile:
        q[P_PROFILE] = 1.0
        q[P_PROFILE_START] = profile.start
        q[P_PROFILE_DS] = profile.spacing
        q[P_PROFILE_N] = profile.z.size
        q[N_PACKED:] = profile.coefficients.ravel()
    else:
        q[P_AMP] = drive.road.A
        q[P_OMEGA] = drive.omega
        q[P_SIN_WTD] = math.sin(drive.omega * drive.delay)
        q[P_COS_WTD] = math.cos(drive.omega * drive.delay)
    q[P_EXACT] = 1.0 if kinematics == "exact" else 0.0
    if gravity:
        q[P_G] = G
        q[P_D0SF:P_D0TR + 1] = static_deflections(p, linear_core)
    q[P_REAR_DELAYED] = 1.0 if rear_road == "zero-before-delay" else 0.0
    q[P_CORE] = linear_core
    return q


@njit(cache=True, inline="always")
def power_law(k, n, D, core):
    """k * sgn(D) * |D|**n : the spring law, and the damper law on the rate.

    With core > 0 and n < 1, the line k * core**(n-1) * D inside |D| < core.
    """
    if D == 0.0:
        return 0.0
    if n < 1.0 and abs(D) < core:
        return k * core ** (n - 1.0) * D
    return k * math.copysign(abs(D) ** n, D)


@njit(cache=True, inline="always")
def power_law_slope(k, n, D, core):
    """d power_law / dD = k n |D|**(n-1); k core**(n-1) inside the linear core.

    Infinite at D = 0 for n < 1 without a core (the stiff path always has one).
    """
    if n < 1.0 and abs(D) < core:
        return k * core ** (n - 1.0)
    if D == 0.0:
        return k if n == 1.0 else (0.0 if n > 1.0 else math.inf)
    return k * n * abs(D) ** (n - 1.0)


@njit(cache=True)
def power_law_energy(k, n, D, core):
    """Energy stored in a power-law spring: k |D|**(n+1) / (n+1) (and its linear core)."""
    if n < 1.0 and abs(D) < core:
        return 0.5 * k * core ** (n - 1.0) * D * D
    if n < 1.0 and core > 0.0:  # the core stores less than the power law up to |D| = core
        return k * (abs(D) ** (n + 1.0) / (n + 1.0) + core ** (n + 1.0) * (0.5 - 1.0 / (n + 1.0)))
    return k * abs(D) ** (n + 1.0) / (n + 1.0)


@njit(cache=True, inline="always")
def profile_at(s, q):
    """Elevation and slope dz/ds of the packed profile at distance s (flat beyond its ends)."""
    start, ds, n = q[P_PROFILE_START], q[P_PROFILE_DS], int(q[P_PROFILE_N])
    if s <= start:
        return q[N_PACKED], 0.0
    i = int((s - start) / ds)
    if i >= n - 1:  # at or past the last sample: its elevation
        c = N_PACKED + 4 * (n - 2)
        return q[c] + ds * (q[c + 1] + ds * (q[c + 2] + ds * q[c + 3])), 0.0
    x = s - (start + i * ds)
    c = N_PACKED + 4 * i
    return (q[c] + x * (q[c + 1] + x * (q[c + 2] + x * q[c + 3])),
            q[c + 1] + x * (2.0 * q[c + 2] + 3.0 * x * q[c + 3]))


@njit(cache=True, inline="always")
def road(t, q):
    """Road heights and rates under the front and rear tire: (u_f, u_f', u_r, u_r')."""
    tr = t - q[P_TD]
    if q[P_PROFILE] != 0.0:
        v = q[P_SPEED]
        z_f, slope_f = profile_at(v * t, q)
        if q[P_REAR_DELAYED] != 0.0 and tr < 0.0:
            return z_f, v * slope_f, 0.0, 0.0
        z_r, slope_r = profile_at(v * t - q[P_WHEELBASE], q)
        return z_f, v * slope_f, z_r, v * slope_r
    A = q[P_AMP]
    w = q[P_OMEGA]
    sin_f = math.sin(w * t)
    cos_f = math.cos(w * t)
    u_f = A * sin_f
    du_f = A * w * cos_f
    if q[P_REAR_DELAYED] != 0.0 and tr < 0.0:
        return u_f, du_f, 0.0, 0.0
    # the rear's phase w (t - T_d) by the angle-difference identity: no second sin and cos
    sin_r = sin_f * q[P_COS_WTD] - cos_f * q[P_SIN_WTD]
    cos_r = cos_f * q[P_COS_WTD] + sin_f * q[P_SIN_WTD]
    return u_f, du_f, A * sin_r, A * w * cos_r


@njit(cache=True, inline="always")
def deflections(t, y, q):
    """Deflections and their rates (D_sf, D_sr, D_tf, D_tr, D_sf', D_sr', D_tf', D_tr'), plus cos(phi) factor."""
    x_m, phi, x_f, x_r, v_m, w_phi, v_f, v_r = y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7]
    a = q[P_A_ARM]
    b = q[P_B_ARM]
    if q[P_EXACT] != 0.0:
        s = math.sin(phi)
        c = math.cos(phi)
    else:
        s = phi
        c = 1.0
    u_f, du_f, u_r, du_r = road(t, q)
    D_sf = q[P_D0SF] + x_m - x_f - a * s
    D_sr = q[P_D0SR] + x_m - x_r + b * s
    D_tf = q[P_D0TF] + x_f - u_f
    D_tr = q[P_D0TR] + x_r - u_r
    dD_sf = v_m - v_f - a * c * w_phi
    dD_sr = v_m - v_r + b * c * w_phi
    dD_tf = v_f - du_f
    dD_tr = v_r - du_r
    return D_sf, D_sr, D_tf, D_tr, dD_sf, dD_sr, dD_tf, dD_tr, c


@njit(cache=True, inline="always")
def forces(t, y, q):
    """Connector forces (F_sf, F_sr, F_tf, F_tr) of spec section 2, and cos(phi) factor."""
    D_sf, D_sr, D_tf, D_tr, dD_sf, dD_sr, dD_tf, dD_tr, c = deflections(t, y, q)
    core = q[P_CORE]
    F_sf = power_law(q[P_KFS], q[P_SFS], D_sf, core) + power_law(q[P_CFS], q[P_DFS], dD_sf, core)
    F_sr = power_law(q[P_KRS], q[P_SRS], D_sr, core) + power_law(q[P_CRS], q[P_DRS], dD_sr, core)
    F_tf = power_law(q[P_KFT], q[P_SFT], D_tf, core) + q[P_CFT] * dD_tf
    F_tr = power_law(q[P_KRT], q[P_SRT], D_tr, core) + q[P_CRT] * dD_tr
    return F_sf, F_sr, F_tf, F_tr, c


@njit(cache=True, inline="always")
def accelerations(t, y, q):
    """(x_m'', phi'', x_f'', x_r'') from the equations of motion (spec section 3)."""
    F_sf, F_sr, F_tf, F_tr, c = forces(t, y, q)
    g = q[P_G]
    acc_m = (-F_sf - F_sr) / q[P_M] - g
    acc_phi = c * (q[P_A_ARM] * F_sf - q[P_B_ARM] * F_sr) / q[P_J]
    acc_f = (F_sf - F_tf) / q[P_MF] - g
    acc_r = (F_sr - F_tr) / q[P_MR] - g
    return acc_m, acc_phi, acc_f, acc_r


# rhs_into and energy_rhs_into are called, not inlined (inline="always"): an inline copies
# the whole force-law tree into each call site, which multiplies the first compile for no
# run-time gain (docs/analytic.md). They allocate nothing: no reference counting (_nrt=False).
@njit(cache=True, _nrt=False)
def rhs_into(t, y, q, dy):
    """First-order form, written into dy (no allocation)."""
    acc_m, acc_phi, acc_f, acc_r = accelerations(t, y, q)
    dy[0] = y[4]
    dy[1] = y[5]
    dy[2] = y[6]
    dy[3] = y[7]
    dy[4] = acc_m
    dy[5] = acc_phi
    dy[6] = acc_f
    dy[7] = acc_r


@njit(cache=True)
def rhs(t, y, q):
    dy = np.empty(8)
    rhs_into(t, y, q, dy)
    return dy


@njit(cache=True)
def jacobian_into(t, y, q, J):
    """d rhs / d y (8 x 8) written into J: the analytic Jacobian the stiff path uses.

    Chain rule through `deflections` and `forces`; with exact kinematics the
    angle also enters through sin(phi) in D_s and cos(phi) in D_s' and the moment arm.
    """
    D_sf, D_sr, D_tf, D_tr, dD_sf, dD_sr, dD_tf, dD_tr, c = deflections(t, y, q)
    F_sf, F_sr, F_tf, F_tr, c = forces(t, y, q)
    a = q[P_A_ARM]
    b = q[P_B_ARM]
    core = q[P_CORE]
    w_phi = y[5]
    dc = -math.sin(y[1]) if q[P_EXACT] != 0.0 else 0.0  # d cos(phi) / d phi (c = 1 small-angle)
    k_sf = power_law_slope(q[P_KFS], q[P_SFS], D_sf, core)
    k_sr = power_law_slope(q[P_KRS], q[P_SRS], D_sr, core)
    k_tf = power_law_slope(q[P_KFT], q[P_SFT], D_tf, core)
    k_tr = power_law_slope(q[P_KRT], q[P_SRT], D_tr, core)
    c_sf = power_law_slope(q[P_CFS], q[P_DFS], dD_sf, core)
    c_sr = power_law_slope(q[P_CRS], q[P_DRS], dD_sr, core)
    # Gradients of the four connector forces over (x_m, phi, x_f, x_r, v_m, w, v_f, v_r);
    # d D_sf / d phi = -a c, d D_sf' / d phi = -a dc w (and +b for the rear).
    G_sf = (k_sf, -a * c * k_sf - a * dc * w_phi * c_sf, -k_sf, 0.0, c_sf, -a * c * c_sf, -c_sf, 0.0)
    G_sr = (k_sr, b * c * k_sr + b * dc * w_phi * c_sr, 0.0, -k_sr, c_sr, b * c * c_sr, 0.0, -c_sr)
    G_tf = (0.0, 0.0, k_tf, 0.0, 0.0, 0.0, q[P_CFT], 0.0)
    G_tr = (0.0, 0.0, 0.0, k_tr, 0.0, 0.0, 0.0, q[P_CRT])
    moment = (a * F_sf - b * F_sr) / q[P_J]
    for j in range(8):
        J[0, j] = 0.0
        J[1, j] = 0.0
        J[2, j] = 0.0
        J[3, j] = 0.0
        J[4, j] = (-G_sf[j] - G_sr[j]) / q[P_M]
        J[5, j] = c * (a * G_sf[j] - b * G_sr[j]) / q[P_J]
        J[6, j] = (G_sf[j] - G_tf[j]) / q[P_MF]
        J[7, j] = (G_sr[j] - G_tr[j]) / q[P_MR]
    J[5, 1] += dc * moment
    J[0, 4] = 1.0
    J[1, 5] = 1.0
    J[2, 6] = 1.0
    J[3, 7] = 1.0


@njit(cache=True)
def body_acceleration_series(t, Y, q):
    """x_m'' at each sample, from the equations (not by differencing). Y has shape (n, 8)."""
    out = np.empty(t.shape[0])
    for i in range(t.shape[0]):
        out[i] = accelerations(t[i], Y[i], q)[0]
    return out


@njit(cache=True)
def energy_rhs(t, z, q):
    """State plus two accumulators: z[8] = energy dissipated, z[9] = work done by the road."""
    dz = np.empty(10)
    energy_rhs_into(t, z, q, dz)
    return dz


@njit(cache=True, _nrt=False)
def energy_rhs_into(t, z, q, dz):
    """`energy_rhs` written into dz (no allocation)."""
    rhs_into(t, z[:8], q, dz[:8])
    D_sf, D_sr, D_tf, D_tr, dD_sf, dD_sr, dD_tf, dD_tr, c = deflections(t, z[:8], q)
    core = q[P_CORE]
    diss = (power_law(q[P_CFS], q[P_DFS], dD_sf, core) * dD_sf
            + power_law(q[P_CRS], q[P_DRS], dD_sr, core) * dD_sr
            + q[P_CFT] * dD_tf * dD_tf + q[P_CRT] * dD_tr * dD_tr)
    F_sf, F_sr, F_tf, F_tr, c = forces(t, z[:8], q)
    u_f, du_f, u_r, du_r = road(t, q)
    dz[8] = diss
    # The road pushes the tire with -F_t (F_t > 0 is tension) and moves with u'.
    dz[9] = -F_tf * du_f - F_tr * du_r


@njit(cache=True)
def mechanical_energy(t, y, q):
    """Kinetic + spring + gravity energy, springs measured from their static deflection."""
    D_sf, D_sr, D_tf, D_tr, dD_sf, dD_sr, dD_tf, dD_tr, c = deflections(t, y, q)
    kinetic = 0.5 * (q[P_M] * y[4] ** 2 + q[P_J] * y[5] ** 2
                     + q[P_MF] * y[6] ** 2 + q[P_MR] * y[7] ** 2)
    core = q[P_CORE]
    stored = (power_law_energy(q[P_KFS], q[P_SFS], D_sf, core)
              + power_law_energy(q[P_KRS], q[P_SRS], D_sr, core)
              + power_law_energy(q[P_KFT], q[P_SFT], D_tf, core)
              + power_law_energy(q[P_KRT], q[P_SRT], D_tr, core))
    potential = q[P_G] * (q[P_M] * y[0] + q[P_MF] * y[2] + q[P_MR] * y[3])
    return kinetic + stored + potential
