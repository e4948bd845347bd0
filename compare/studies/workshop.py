"""The tutorial's exercises: students build in Exudyn, a check compares with the reference.

Each exercise has a reference solution here (independent of the student's build: a
closed form or a tight ODE solve) and a check `check_*(...) -> (ok, text)` that passes only
when the student's build agrees with it; on "not yet" the text is a hint, the answer only
once it is right. docs/tutorial.ipynb (written by `write`, run by the teaching command) is
the tutorial; tests/test_workshop.py shows that each check fails on a wrong build and passes
on the reference.

1. tire damping c_t in the quarter car, in the ODE and in the Exudyn build;
2. gravity with LoadCoordinate, and the static equilibrium (closed form);
3. a cab on mounts: a second rigid body (heave and pitch) on front and rear linear
   spring-dampers on the sprung mass;
4. modes: wheel hop from sqrt((k_t + k_s) / m_u) / 2 pi against `compare.modes`.
"""

from __future__ import annotations

import math

import numpy as np

NOTEBOOK = "tutorial.ipynb"
G = 9.81  # m/s^2
T = np.arange(501) * 0.01  # the exercises' record: 0-5 s every 0.01 s
C_T = 800.0  # N s/m, the tire damping of exercise 1
# exercise 3: the cab (mass, pitch inertia about its centre of mass) and its two mounts, at
# a_f ahead of and a_r behind its centre; unequal, so that the road's heave also pitches it
CAB = {"m_c": 60.0, "J_c": 25.0, "a_f": 0.5, "a_r": 0.8, "k_cf": 30000.0, "c_cf": 1500.0,
       "k_cr": 20000.0, "c_cr": 1000.0}
SERIES_RTOL = 1e-4  # of the reference's peak: RK44 at 1 ms is far better, a wrong term far worse


def quarter_car(**extra) -> dict:
    """The quarter car's parameters (`quarter_car.system.NOMINAL`) with `extra` added."""
    from quarter_car.system import NOMINAL

    return {**NOMINAL, **extra}


def law(k, n, x):
    """k sgn(x) |x|**n."""
    return k * math.copysign(abs(x) ** n, x)


def reference_series(c_t: float = 0.0) -> np.ndarray:
    """z_s'' on T from a tight DOP853 solve of the quarter car (tire damping c_t)."""
    return _reference(c_t=c_t)[:, 0]


def cab_reference(cab: dict = CAB) -> tuple[np.ndarray, np.ndarray]:
    """The cab's heave and pitch accelerations (z_c'', theta_c'') on T from a tight DOP853
    solve of the quarter car with the cab on its two mounts (exact rigid-body kinematics:
    a mount point at a_f ahead of the cab's centre rises by a_f sin(theta_c))."""
    a = _reference(cab=cab)
    return a[:, 1], a[:, 2]


def _reference(c_t: float = 0.0, cab: dict | None = None) -> np.ndarray:
    """(z_s'', z_c'', theta_c'') on T, shape (n, 3); the cab's columns zero without a cab.

    Written from the free-body diagrams, not from anyone's Exudyn build: each mount's
    force F = k D + c D' with D the vertical distance of its point on the cab from the
    sprung mass (tension positive), pulling the cab down and the sprung mass up; its
    moment about the cab's centre is the lever (+a_f cos(theta_c) ahead, -a_r cos behind)
    times the force on the cab."""
    from scipy.integrate import solve_ivp

    q, c = quarter_car(), cab or {}
    omega = 2 * math.pi * q["v"] / q["lambda"]

    def rhs(t, y):
        z_s, z_u, z_c, th, v_s, v_u, v_c, w = y
        road, road_t = q["A"] * math.sin(omega * t), q["A"] * omega * math.cos(omega * t)
        F_s = law(q["k_s"], q["s"], z_s - z_u) + law(q["c_s"], q["d"], v_s - v_u)
        F_t = q["k_t"] * (z_u - road) + c_t * (v_u - road_t)
        F_f = F_r = M_c = a_c = 0.0
        if cab:
            lever_f, lever_r = c["a_f"] * math.cos(th), -c["a_r"] * math.cos(th)
            F_f = (c["k_cf"] * (z_c + c["a_f"] * math.sin(th) - z_s)
                   + c["c_cf"] * (v_c + lever_f * w - v_s))
            F_r = (c["k_cr"] * (z_c - c["a_r"] * math.sin(th) - z_s)
                   + c["c_cr"] * (v_c + lever_r * w - v_s))
            a_c, M_c = -(F_f + F_r) / c["m_c"], -(lever_f * F_f + lever_r * F_r) / c["J_c"]
        return [v_s, v_u, v_c, w, (F_f + F_r - F_s) / q["m_s"], (F_s - F_t) / q["m_u"], a_c, M_c]

    sol = solve_ivp(rhs, (0.0, T[-1]), [0.0] * 8, method="DOP853", t_eval=T, rtol=1e-11,
                    atol=1e-13)
    rates = [rhs(t, y) for t, y in zip(sol.t, sol.y.T)]
    return np.array([[r[4], r[6], r[7]] for r in rates])  # z_s'', z_c'', theta_c''


def _series_check(name: str, series, reference: np.ndarray, hint: str) -> tuple[bool, str]:
    try:  # a hand-out cell not filled in holds `...`: "not yet", never a traceback
        series = None if series is None or series is ... else np.asarray(series, dtype=float)
    except (TypeError, ValueError):
        series = None
    if series is None or series.shape != reference.shape:
        return False, (f"{name}: give an array of {reference.size} samples (0-5 s every "
                       f"0.01 s), got {None if series is None else series.shape}")
    d = float(np.max(np.abs(series - reference)) / np.max(np.abs(reference)))
    if not np.isfinite(d) or d > SERIES_RTOL:
        return False, f"{name} differs from the reference by {d:.1e} of its peak. {hint}"
    return True, f"{name} agrees with the reference to {d:.1e} of its peak"


def check_tire_damping(ode_series, exudyn_series) -> tuple[bool, str]:
    """Exercise 1: both builds' z_s'' with c_t = C_T against the tight reference.

    Parameters
    ----------
    ode_series, exudyn_series : array
        z_s'' on T from the student's ODE and Exudyn builds with tire damping C_T.

    Returns
    -------
    (bool, str)

    Example
    -------
    >>> check_tire_damping(None, None)[0]
    False
    """
    reference = reference_series(c_t=C_T)
    hint = ("The tire force is k_t (z_u - z) + c_t (z_u' - z'): the damper acts on the "
            "rate of the tire's deflection, road rate included.")
    results = [_series_check(n, s, reference, hint)
               for n, s in (("your ODE", ode_series), ("your Exudyn build", exudyn_series))]
    return all(ok for ok, _ in results), "; ".join(text for _, text in results)


def static_equilibrium() -> tuple[float, float]:
    """Exercise 2's closed form: (z_s, z_u) at rest under gravity, heights from unloaded.

    The tire carries both weights, k_t z_u = -(m_s + m_u) g; the suspension the body's:
    F_s = -m_s g (compression), so D = -(m_s g / k_s)**(1/s).
    """
    q = quarter_car()
    z_u = -(q["m_s"] + q["m_u"]) * G / q["k_t"]
    return z_u - (q["m_s"] * G / q["k_s"]) ** (1 / q["s"]), z_u


def check_static_equilibrium(z_s, z_u) -> tuple[bool, str]:
    """Exercise 2: the student's static heights (from Exudyn, with LoadCoordinate weights)
    against the closed form, to 1e-6 relative.

    Example
    -------
    >>> check_static_equilibrium(0.0, 0.0)[0]
    False
    """
    if z_s is None or z_u is None or z_s is ... or z_u is ...:
        return False, "set z_s and z_u to the heights your build comes to rest at"
    ref_s, ref_u = static_equilibrium()
    worst = max(abs(z_s - ref_s) / abs(ref_s), abs(z_u - ref_u) / abs(ref_u))
    if not worst <= 1e-6:
        return False, (f"{worst:.1e} off (relative). Is every mass weighed (a "
                       "LoadCoordinate of -m g on each mass's coordinate), and is the "
                       "system at rest (a static solve, or a run long enough to settle)?")
    return True, (f"z_s = {ref_s * 1000:.2f} mm, z_u = {ref_u * 1000:.2f} mm: the tire "
                  f"carries both weights, the suspension the body's ({worst:.0e} off)")


def check_cab(heave_series, pitch_series) -> tuple[bool, str]:
    """Exercise 3: the cab's heave and pitch accelerations (a rigid body CAB["m_c"],
    CAB["J_c"] on a front and a rear linear mount on the sprung mass) against the tight
    reference `cab_reference`, each to SERIES_RTOL of its peak.

    Parameters
    ----------
    heave_series, pitch_series : array
        z_c'' (m/s^2) and theta_c'' (rad/s^2) on T from the student's Exudyn build.

    Returns
    -------
    (bool, str)

    Example
    -------
    >>> check_cab(None, None)[0]
    False
    """
    heave, pitch = cab_reference()
    hint = ("Each mount connects a point on the cab (a_f ahead of its centre, a_r behind) "
            "to the sprung mass (not to the ground), vertically: its force acts on both, "
            "equal and opposite, and turns the cab about its centre.")
    results = [_series_check(n, s, r, hint) for n, s, r in
               (("the cab's heave acceleration", heave_series, heave),
                ("the cab's pitch acceleration", pitch_series, pitch))]
    return all(ok for ok, _ in results), "; ".join(text for _, text in results)


def check_wheel_hop(predicted_hz) -> tuple[bool, str]:
    """Exercise 4: the front axle's hop predicted from sqrt((k_ft + k_fs) / m_f) / 2 pi
    against `compare.modes` in the truck's linear limit, within 2 %.

    Example
    -------
    >>> check_wheel_hop(1.0)[0]   # doctest: +SKIP
    False
    """
    import compare

    linear = {n: 1.0 for n in ("s_fs", "s_rs", "s_ft", "s_rt", "d_fs", "d_rs")}
    modes = compare.modes("analytic", linear)["analytic"]
    f = modes["frequencies_hz"][modes["names"].index("front axle hop")]
    if predicted_hz is None or predicted_hz is ... or not abs(predicted_hz - f) <= 0.02 * f:
        return False, ("the axle moves, the body hardly does: which springs hold the axle "
                       "to something that stays still, and what does it weigh?")
    return True, (f"the modes give {f:.2f} Hz, you predicted {predicted_hz:.2f} Hz: the axle "
                  "bounces between the tire and the suspension as if the body stood still "
                  f"({abs(predicted_hz - f) / f:.1%} off: the body does move a little)")
