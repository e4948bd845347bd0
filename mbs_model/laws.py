"""The truck's force laws (spec section 2) as Exudyn connector user functions, and the values
they read.

The same law code serves both user-function kinds: "symbolic" records it once with
exudyn.symbolic named Reals (`SymbolicOps`; evaluated in C++, values changed with SetValue),
"python" calls it with plain floats read from a dict at every evaluation (`PythonOps`). It
is written independently of analytic_model; only the parameter values are shared.

Linear core (the laws of the exponents in `cores`): inside |x| < DELTA each such law with
exponent n < 1 is the straight line k * DELTA**(n-1) * x through 0 that meets it at
|x| = DELTA (the same DELTA for deflections, m, and rates, m/s; laws with n >= 1
untouched), as the analytic model's `linear_core`. DELTA and the line's slope are named
values of the laws (`core_<n>`, `slope_<n>`, `core_values`), changed in place (no rebuild).
"""

from __future__ import annotations

import math

import exudyn as exu

from firetruck_core import Drive, ParameterSet, static_deflections
from firetruck_core.road import ProfileRoad, SineRoad
from firetruck_core.scenario import MAX_LINEAR_CORE

esym = exu.symbolic

# The power laws with an exponent (coefficient, exponent): the ones the linear core can change.
SPRING_LAWS = (("k_fs", "s_fs"), ("k_rs", "s_rs"), ("k_ft", "s_ft"), ("k_rt", "s_rt"))
DAMPER_LAWS = (("c_fs", "d_fs"), ("c_rs", "d_rs"))
POWER_LAWS = SPRING_LAWS + DAMPER_LAWS
# Values the force laws read; everything else is an item parameter (mass, inertia, positions).
# core_<n> / slope_<n>: the linear core of the law with exponent n (core 0 = the pure law).
LAW_NAMES = (("k_fs", "s_fs", "c_fs", "d_fs", "k_rs", "s_rs", "c_rs", "d_rs",
              "k_ft", "s_ft", "c_ft", "k_rt", "s_rt", "c_rt",
              "A", "omega", "T_d", "t_rear_on", "D0_sf", "D0_sr", "D0_tf", "D0_tr",
              "speed", "wheelbase")
             + tuple(f"{kind}_{n}" for _, n in POWER_LAWS for kind in ("core", "slope")))


class PythonOps:
    """Float versions of the few functions the force laws use."""

    @staticmethod
    def sign(x):
        return (x > 0.0) - (x < 0.0)

    abs = staticmethod(abs)
    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)

    @staticmethod
    def step(t, t_on):  # 0 before t_on, 1 from t_on on
        return 0.0 if t < t_on else 1.0

    @staticmethod
    def if_then_else(condition, if_true, if_false):
        return if_true if condition else if_false


class SymbolicOps:
    """exudyn.symbolic versions of the same functions: the laws are recorded as expressions."""

    sign = staticmethod(esym.sign)
    abs = staticmethod(esym.abs)
    sin = staticmethod(esym.sin)
    cos = staticmethod(esym.cos)

    @staticmethod
    def step(t, t_on):
        return esym.IfThenElse(t < t_on, esym.Real(0.0), esym.Real(1.0))

    if_then_else = staticmethod(esym.IfThenElse)  # evaluates only the branch it takes


def force_laws(P, ops, gravity: bool, delayed_rear: bool, cores: tuple[str, ...] = (),
               window: int = 0):
    """The four connector user functions of spec section 2, reading their values from P.

    Terms an option switches off are left out of a law when it is built, not multiplied
    by zero at every call: each operation costs time in every RK stage, so only the laws
    whose exponent is in `cores` get the linear core's test and branch (docs/mbs.md, Build).

    Parameters
    ----------
    P : dict
        The values the laws read (LAW_NAMES; `law_values`), exudyn.symbolic Reals or floats;
        with a profile road also "road_front", "road_rear", each wheel's window of spline
        pieces (`RoadWindows`).
    ops : type
        SymbolicOps (record expressions) or PythonOps (float callbacks).
    gravity : bool
        Springs at their static deflection D0 + D.
    delayed_rear : bool
        No rear road before T_d (rear_road "zero-before-delay").
    cores : tuple of str
        The exponents whose laws have a linear core.
    window : int
        0: the sine road, u(t) = A sin(omega t); > 0: a sampled profile read through
        windows of this many spline pieces.

    Returns
    -------
    tuple of callable
        (front suspension, rear suspension, front tire, rear tire), each with Exudyn's
        springForceUserFunction signature.

    Examples
    --------
    >>> from firetruck_core import nominal
    >>> P = law_values(nominal(), False, "as-written")
    >>> front, rear, tire_front, tire_rear = force_laws(P, PythonOps, False, False)
    >>> front(None, 0.0, 0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.0, 0.0, 0.0)  # at rest
    [0.0, 0.0, 0.0]
    """
    power = _power_law(P, ops, cores)

    def preload(name, D):  # static deflection (gravity option) + deflection from it
        return P[name] + D if gravity else D

    def suspension_front(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        D_sf = preload("D0_sf", displacement[1])
        return [0.0, power("k_fs", "s_fs", D_sf) + power("c_fs", "d_fs", velocity[1]), 0.0]

    def suspension_rear(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        D_sr = preload("D0_sr", displacement[1])
        return [0.0, power("k_rs", "s_rs", D_sr) + power("c_rs", "d_rs", velocity[1]), 0.0]

    front_tire, rear_tire = _tire_laws(P, ops, power, preload, delayed_rear)
    tires = (_profile_tires(P, ops, window, front_tire, rear_tire) if window
             else _sine_tires(P, ops, front_tire, rear_tire))
    return (suspension_front, suspension_rear, *tires)


def _tire_laws(P, ops, power, preload, delayed_rear):
    """The tire laws on a road of height u and rate du, (front, rear); the rear with its
    "zero-before-delay" switch when `delayed_rear`."""

    def front_tire(displacement, velocity, u, du):
        D_tf = preload("D0_tf", displacement) - u
        dD_tf = velocity - du
        return power("k_ft", "s_ft", D_tf) + P["c_ft"] * dD_tf

    def rear_tire(t, displacement, velocity, u, du):
        if delayed_rear:  # "zero-before-delay": no road before T_d
            on = ops.step(t, P["t_rear_on"])
            u, du = on * u, on * du
        D_tr = preload("D0_tr", displacement) - u
        dD_tr = velocity - du
        return power("k_rt", "s_rt", D_tr) + P["c_rt"] * dD_tr

    return front_tire, rear_tire


def _power_law(P, ops, cores):
    """power(k, n, D): k * sgn(D) * |D|**n, or inside its linear core (|D| < core_n, set by
    `Truck.set_linear_core`) the line slope_n * D that meets it at |D| = core_n; only the
    laws of `cores` have the core."""

    def power(k, n, D):
        law = P[k] * ops.sign(D) * ops.abs(D) ** P[n]
        if n not in cores:
            return law
        return ops.if_then_else(ops.abs(D) < P[f"core_{n}"], P[f"slope_{n}"] * D, law)

    return power


def _sine_tires(P, ops, front_tire, rear_tire):
    """The tire user functions on the spec's sine road u = A sin(omega t), the rear T_d later."""

    def tire_front(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        A, w = P["A"], P["omega"]
        return front_tire(displacement, velocity, A * ops.sin(w * t), A * w * ops.cos(w * t))

    def tire_rear(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        A, w = P["A"], P["omega"]
        return rear_tire(t, displacement, velocity, A * ops.sin(w * (t - P["T_d"])),
                         A * w * ops.cos(w * (t - P["T_d"])))

    return tire_front, tire_rear


def _profile_tires(P, ops, window, front_tire, rear_tire):
    """The tire user functions on a sampled profile: its spline pieces under each wheel, in
    P["road_front"], P["road_rear"] (`RoadWindows`), the front at s = v t, the rear at
    s = v t - L."""

    def road_at(W, s):
        """(z, dz/ds) at distance s from the window W of pieces: a balanced tree of
        comparisons with the pieces' ends picks the piece (log2(window) of them)."""
        def piece(j):
            x = s - W[j][1]
            c0, c1, c2, c3 = (W[j][2 + i] for i in range(4))
            return c0 + x * (c1 + x * (c2 + x * c3)), c1 + x * (2.0 * c2 + 3.0 * x * c3)

        def tree(first, last):
            if first == last:
                return piece(first)
            mid = (first + last) // 2
            below = s < W[mid][0]  # inside piece mid or before it
            (z_low, dz_low), (z_high, dz_high) = tree(first, mid), tree(mid + 1, last)
            return ops.if_then_else(below, z_low, z_high), ops.if_then_else(below, dz_low, dz_high)

        return tree(0, window - 1)

    def tire_front(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        z, dz = road_at(P["road_front"], P["speed"] * t)
        return front_tire(displacement, velocity, z, P["speed"] * dz)

    def tire_rear(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        u, dz = road_at(P["road_rear"], P["speed"] * t - P["wheelbase"])
        return rear_tire(t, displacement, velocity, u, P["speed"] * dz)

    return tire_front, tire_rear


def law_values(p: ParameterSet, gravity: bool, rear_road: str, linear_core: float = 0.0,
               road: SineRoad | ProfileRoad | None = None) -> dict[str, float]:
    """The values the force laws read (LAW_NAMES, but the profile windows).

    Parameters
    ----------
    p : ParameterSet
        The truck.
    gravity : bool
        With the static deflections D0_* (else 0).
    rear_road : str
        "as-written" or "zero-before-delay" (then t_rear_on = T_d, else -1).
    linear_core : float
        DELTA of the laws with exponent below 1 (`core_values`).
    road : SineRoad, ProfileRoad or None
        The road; None: the parameter set's sine.

    Returns
    -------
    dict
        name -> float.

    Examples
    --------
    >>> from firetruck_core import nominal
    >>> law_values(nominal(), False, "as-written")["t_rear_on"]
    -1.0
    """
    drive = Drive.of(p, rear_road, road)
    values = {n: float(p[n]) for n in LAW_NAMES if n in p}
    values["omega"] = drive.omega if isinstance(drive.road, SineRoad) else 0.0
    values["speed"], values["wheelbase"] = drive.speed, drive.wheelbase
    values["T_d"] = drive.delay
    values["t_rear_on"] = values["T_d"] if rear_road == "zero-before-delay" else -1.0
    values.update(core_values(p, gravity, linear_core))
    return values


def core_values(p: ParameterSet, gravity: bool, linear_core: float) -> dict[str, float]:
    """The law values that depend on the linear core DELTA.

    Each law with exponent n < 1 is the line k * DELTA**(n - 1) * D inside |D| < DELTA
    (laws with n >= 1 keep core 0, so they are never replaced); the static deflections of
    the gravity option change with it.

    Parameters
    ----------
    p : ParameterSet
        The truck's parameters (coefficients, exponents, masses for the static deflections).
    gravity : bool
        Whether the static deflections D0_* are computed (at this DELTA) or 0.
    linear_core : float
        DELTA in [0, MAX_LINEAR_CORE] (m, m/s); 0 = the spec's laws.

    Returns
    -------
    dict
        core_<n>, slope_<n> of every power law and D0_sf, D0_sr, D0_tf, D0_tr.

    Examples
    --------
    >>> from firetruck_core import nominal
    >>> values = core_values(nominal().replace(d_rs=0.5), False, 1e-4)
    >>> values["core_d_rs"], values["core_d_fs"]
    (0.0001, 0.0)
    """
    if not (math.isfinite(linear_core) and 0.0 <= linear_core <= MAX_LINEAR_CORE):
        raise ValueError(f"linear_core = {linear_core!r} must be in [0, {MAX_LINEAR_CORE:g}] "
                         "(m, m/s)")
    values = {}
    for k, n in POWER_LAWS:
        core = linear_core if p[n] < 1.0 else 0.0
        values[f"core_{n}"] = core
        values[f"slope_{n}"] = p[k] * core ** (p[n] - 1.0) if core > 0.0 else 0.0
    D0 = static_deflections(p, linear_core) if gravity else (0.0, 0.0, 0.0, 0.0)
    values.update(zip(("D0_sf", "D0_sr", "D0_tf", "D0_tr"), map(float, D0)))
    return values


def core_frequency(p: ParameterSet, linear_core: float) -> float:
    """The highest angular frequency (rad/s) of a spring law's linear core, 0 if none.

    Inside its core a spring with exponent n < 1 is linear with slope S = k * DELTA**(n-1);
    on the mass it moves, mu, it oscillates at sqrt(S / mu): a tire moves its axle, a
    suspension the axle against the body's mass at the attachment point, 1 / (1/m + a**2/J)
    at the front (b at the rear), so mu is their reduced mass.

    Parameters
    ----------
    p : ParameterSet
        The truck.
    linear_core : float
        DELTA (m); 0: no core, frequency 0.

    Returns
    -------
    float
        rad/s.

    Examples
    --------
    >>> from firetruck_core import nominal
    >>> core_frequency(nominal(), 1e-6)  # no spring exponent below 1
    0.0
    """
    if linear_core <= 0.0:
        return 0.0

    def reduced(m1, m2):
        return m1 * m2 / (m1 + m2)

    body_front = 1.0 / (1.0 / p.m + p.a ** 2 / p.J)
    body_rear = 1.0 / (1.0 / p.m + p.b ** 2 / p.J)
    masses = {"s_fs": reduced(p.m_f, body_front), "s_rs": reduced(p.m_r, body_rear),
              "s_ft": p.m_f, "s_rt": p.m_r}
    return max((math.sqrt(p[k] * linear_core ** (p[n] - 1.0) / masses[n])
                for k, n in SPRING_LAWS if p[n] < 1.0), default=0.0)


def exponents_below_one(params: ParameterSet, laws=POWER_LAWS) -> list[str]:
    """The exponents of `laws` that are below 1: those laws get a linear core.

    Parameters
    ----------
    params : ParameterSet
        The truck.
    laws : tuple of (str, str)
        (coefficient, exponent) pairs: POWER_LAWS, SPRING_LAWS or DAMPER_LAWS.

    Returns
    -------
    list of str
        Exponent names, in the order of `laws`.

    Examples
    --------
    >>> from firetruck_core import nominal
    >>> exponents_below_one(nominal().replace(d_rs=0.5, s_ft=0.7))
    ['s_ft', 'd_rs']
    """
    return [n for _, n in laws if params[n] < 1.0]
