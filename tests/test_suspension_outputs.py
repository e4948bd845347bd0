"""Road holding (`tire_load_f`, `tire_load_r`) and rattle space (`travel_f`, `travel_r`) of
both trucks (firetruck_core.metrics.suspension_metrics), each against an independent truth:

- the linear 4-DOF frequency response in closed form (`analytic_model.linear`): the
  steady-state tire-force and deflection amplitudes give the RMS (amplitude / sqrt 2) and
  the peak deflection (the amplitude) of the record after the start-up transient;
- the other model: the MBS against the ODE at exact kinematics, within the error bars of
  the runs;
- statics: the wheel loads carry the truck's weight, split by the lever rule, and are
  what the gravity option's tires carry at rest;
- momentum: the impulse of the dynamic tire forces is the change of the truck's momentum
  (so the dynamic force is the force about static, with the sign of the spec's forces).
"""

import math

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

import analytic_model
import mbs_model
from analytic_model import linear
from firetruck_core import Drive, G, OutputGrid, nominal, static_forces
from firetruck_core.metrics import (METRIC_UNITS, METRICS, SUSPENSION_METRICS,
                                    suspension_metrics)
from firetruck_core.statics import static_wheel_loads

TIGHT = dict(rtol=1e-11, atol=1e-14)
# The road's period at the nominal speed and wavelength is 20 m / (50/3.6 m/s) = 1.44 s,
# 144 samples: from 35.61 s to 50 s the record holds 1440 samples, exactly 10 periods, so
# the samples of a pure harmonic have RMS = amplitude / sqrt(2) exactly, and the largest
# sample is within cos(pi / 144) (2.4e-4) of the amplitude.
T_START = 35.61
PERIOD_SAMPLES = 144


def test_every_metric_has_its_unit():
    assert set(METRIC_UNITS) == set(METRICS)
    assert {METRIC_UNITS[n] for n in ("tire_load_f", "tire_load_r")} == {"1"}
    assert {METRIC_UNITS[n] for n in ("travel_f", "travel_r")} == {"m"}


@pytest.mark.parametrize("p", [nominal(), nominal().replace(a=1.2, b=2.9, m_f=900.0),
                               nominal().replace(m=3000.0, m_r=50.0)])
def test_static_wheel_loads_carry_the_weight_split_by_the_lever_rule(p):
    """Truth: statics of the rigid truck: the loads sum to (m + m_f + m_r) g, and the body's
    share W - m_axle g splits as b : a (moments about the centre of mass)."""
    W_f, W_r = static_wheel_loads(p)
    assert W_f + W_r == pytest.approx((p.m + p.m_f + p.m_r) * G, rel=1e-14)
    body_f, body_r = W_f - p.m_f * G, W_r - p.m_r * G
    assert body_f * p.a == pytest.approx(body_r * p.b, rel=1e-13)
    assert body_f + body_r == pytest.approx(p.m * G, rel=1e-14)


@pytest.mark.parametrize("kinematics", ["small-angle", "exact"])
def test_the_gravity_options_tires_carry_the_static_wheel_loads_at_rest(kinematics):
    """Truth: the gravity option's truck on a flat road stays at rest (its equilibrium), its
    tire forces -W_f, -W_r; its dynamic tire force and travel are zero (round-off)."""
    p = nominal().replace(A=0.0)
    r = analytic_model.simulate(p, analytic_model.Settings(
        kinematics=kinematics, gravity=True, grid=OutputGrid(t_end=2.0)))
    assert r.ok, r.reason
    F = r.forces()
    W_f, W_r = static_wheel_loads(p)
    assert np.allclose(F["F_tf"], -W_f, rtol=1e-9, atol=0)
    assert np.allclose(F["F_tr"], -W_r, rtol=1e-9, atol=0)
    assert r.metrics["tire_load_f"] < 1e-9 and r.metrics["tire_load_r"] < 1e-9
    assert r.metrics["travel_f"] < 1e-9 and r.metrics["travel_r"] < 1e-9


P_LINEAR = linear.linearised(nominal())


def _harmonic(Z: complex, t: np.ndarray) -> np.ndarray:
    """Im(Z exp(i omega t)) at the road's frequency."""
    return (Z * np.exp(1j * Drive.of(P_LINEAR).omega * t)).imag


def _closed_form(t: np.ndarray) -> dict:
    """The four outputs of the steady state at the samples t, and the amplitudes' RMS and
    peak (amplitude / sqrt 2, amplitude) they equal up to the sampling (see T_START)."""
    F_tf, F_tr = linear.steady_state_tire_forces(P_LINEAR)
    D_sf, D_sr = linear.steady_state_suspension_deflections(P_LINEAR)
    W_f, W_r = static_wheel_loads(P_LINEAR)
    sampled = {"tire_load_f": np.sqrt(np.mean(_harmonic(F_tf, t) ** 2)) / W_f,
               "tire_load_r": np.sqrt(np.mean(_harmonic(F_tr, t) ** 2)) / W_r,
               "travel_f": np.max(np.abs(_harmonic(D_sf, t))),
               "travel_r": np.max(np.abs(_harmonic(D_sr, t)))}
    amplitude = {"tire_load_f": abs(F_tf) / math.sqrt(2) / W_f,
                 "tire_load_r": abs(F_tr) / math.sqrt(2) / W_r,
                 "travel_f": abs(D_sf), "travel_r": abs(D_sr)}
    return sampled, amplitude


@pytest.mark.parametrize("gravity", [False, True])
def test_linear_limit_matches_the_closed_form_frequency_response(gravity):
    """Truth: the linear 4-DOF frequency response (`analytic_model.linear`), its tire-force
    transfer (k_t + i omega c_t)(X_axle - U) and deflection transfer X_m - X_axle -/+ a, b Phi.

    The window t >= 35.61 s holds 10 road periods (T_START). Tolerance: the transient left
    at 35.61 s is exp(-sigma t) = 8e-31 of its start (sigma = 1.95 1/s, the slowest decay
    rate of the linear model, asserted below 1e-12 here), far below the tight solve's
    error (rtol 1e-11): 1e-7 relative, as the body acceleration's steady state in
    tests/test_analytic.py. For linear springs the gravity pre-load cancels exactly, so the
    same numbers with gravity (the static load subtracted)."""
    p = P_LINEAR
    assert math.exp(-linear.slowest_decay_rate(p) * T_START) < 1e-12
    r = analytic_model.simulate(p, analytic_model.Settings(rms_t_start=T_START, gravity=gravity,
                                                           **TIGHT))
    assert r.ok and r.kinematics == "small-angle", r.reason
    t = r.time[r.time >= T_START - 1e-9]
    assert t.size == 10 * PERIOD_SAMPLES
    sampled, amplitude = _closed_form(t)
    for name in SUSPENSION_METRICS:
        assert r.metrics[name] == pytest.approx(sampled[name], rel=1e-7), name
    # the sampling's own truth: RMS = amplitude / sqrt(2) over whole periods, and the
    # largest sample within cos(pi/144) of the amplitude
    for name in ("tire_load_f", "tire_load_r"):
        assert sampled[name] == pytest.approx(amplitude[name], rel=1e-12)
    for name in ("travel_f", "travel_r"):
        assert math.cos(math.pi / PERIOD_SAMPLES) * amplitude[name] <= sampled[name] \
            <= amplitude[name] * (1 + 1e-12)


def test_mbs_linear_limit_matches_the_closed_form_frequency_response():
    """Truth: as above, for the MBS (its default, checked solve), the transient gone (as
    above). The MBS has exact kinematics (sin phi, moment arm cos phi), which the closed
    form's small angle leaves out: in the dynamics terms of relative size phi**2 / 2 = 4.3e-5
    at the pitch amplitude phi = 9.3e-3 rad (asserted): tolerance 1e-4, as for the MBS's
    x_m'' against the closed form in tests/test_mbs_model.py. A deflection has besides the
    geometric term a (phi - sin phi) <= a phi**3 / 6 (4.7e-7 m at the front, 1.5e-4 of its
    3.1 mm: the deflection is a small difference of the 25-32 mm motions), added to its
    tolerance."""
    p = P_LINEAR
    phi = abs(linear.steady_state_amplitudes(p)[1])
    assert phi ** 2 / 2 < 5e-5
    r = mbs_model.simulate(p, mbs_model.Settings(rms_t_start=T_START))
    assert r.ok, r.reason
    sampled, _ = _closed_form(r.time[r.time >= T_START - 1e-9])
    geometric = {"tire_load_f": 0.0, "tire_load_r": 0.0, "travel_f": p.a * phi ** 3 / 6,
                 "travel_r": p.b * phi ** 3 / 6}
    for name in SUSPENSION_METRICS:
        error = abs(r.metrics[name] - sampled[name])
        assert error <= 1e-4 * sampled[name] + geometric[name], (name, error)


def _mbs(p, gravity: bool, **mbs_options):
    return mbs_model.simulate(p, mbs_model.Settings(gravity=gravity, **mbs_options))


@pytest.mark.parametrize("changes,gravity", [({}, False), ({"k_rs": 2e5}, False), ({}, True)])
def test_mbs_matches_the_ode_at_exact_kinematics_within_the_error_bars(changes, gravity):
    """Truth: the other model. The MBS (its default run, checked at step h against 2 h) and
    the ODE (exact kinematics) agree in all four outputs within the sum of their error bars,
    each output's bar made by the rule of the run's own check: the MBS's the change of the
    output from the step 2 h to the accepted h (as its RMS estimate, `rms_change`), the
    ODE's the change from rtol 1e-9 to its rtol 1e-11. Measured: differences of 4e-10 to
    1e-6 relative (the largest tire_load_r at k_rs = 50 %), at most 0.4 of bars of 5e-8 to
    2.6e-6."""
    p = nominal().replace(changes)
    mbs = _mbs(p, gravity)
    assert mbs.ok and mbs.solver["accuracy"]["passed"], mbs.reason
    h = mbs.solver["step_size"]
    coarse = _mbs(p, gravity, step_size=2 * h, accuracy_check=False)
    ode = [analytic_model.simulate(p, analytic_model.Settings(
        kinematics="exact", gravity=gravity, rtol=rtol, atol=rtol * 1e-3)) for rtol in (1e-11, 1e-9)]
    assert coarse.ok and all(r.ok for r in ode)
    for name in SUSPENSION_METRICS:
        bar = abs(mbs.metrics[name] - coarse.metrics[name]) + abs(ode[0].metrics[name]
                                                                   - ode[1].metrics[name])
        assert abs(mbs.metrics[name] - ode[0].metrics[name]) <= bar, (name, bar)
        assert bar <= 1e-5 * ode[0].metrics[name], (name, bar)  # a bar, not a shrug


def _momentum_residual(p, gravity: bool, dt: float):
    """The run on a grid of dt, and max |impulse of the dynamic tire forces + momentum|
    relative to max |momentum| (see the test below)."""
    r = analytic_model.simulate(p, analytic_model.Settings(
        gravity=gravity, grid=OutputGrid(t_end=5.0, dt=dt), **TIGHT))
    assert r.ok, r.reason
    F = r.forces()
    F0 = static_forces(p) if gravity else (0.0,) * 4
    dynamic = F["F_tf"].to_numpy() - F0[2] + F["F_tr"].to_numpy() - F0[3]
    impulse = cumulative_simpson(dynamic, x=r.time, initial=0.0)
    momentum = (p.m * r.state("x_m_dot") + p.m_f * r.state("x_f_dot")
                + p.m_r * r.state("x_r_dot"))
    return r, F, float(np.max(np.abs(impulse + momentum)) / np.max(np.abs(momentum)))


@pytest.mark.parametrize("gravity", [False, True])
def test_the_impulse_of_the_dynamic_tire_forces_is_the_change_of_momentum(gravity):
    """Truth: Newton's second law of the whole truck (the four equations of motion summed):
    m x_m'' + m_f x_f'' + m_r x_r'' = -(F_tf - F_tf0) - (F_tr - F_tr0), the dynamic tire
    forces (+ = tension) about static, gravity and the static loads cancelling. So their
    integral over [0, t] is minus the momentum m x_m' + m_f x_f' + m_r x_r' at t (0 at
    t = 0), from the velocity states, not from any force law (a wrong sign or static part
    would leave a residual of order 1). The integral is Simpson's rule on the samples, whose
    error the test measures by convergence: with the nominal laws' kinks at zero (|D|**1.1,
    |D'|**2.2) it falls as dt**2 (measured 1.5e-5 at 1 ms, 3.8e-6 at 0.5 ms), so halving
    dt must cut the residual by 3 at least, and at 1 ms it is below 1e-4."""
    p = nominal()
    r, F, coarse = _momentum_residual(p, gravity, 1e-3)
    _, _, fine = _momentum_residual(p, gravity, 5e-4)
    assert coarse < 1e-4 and fine < coarse / 3, (coarse, fine)
    W_f, W_r = static_wheel_loads(p)
    F0 = static_forces(p) if gravity else (0.0,) * 4
    assert r.metrics["tire_load_f"] == pytest.approx(
        np.sqrt(np.mean((F["F_tf"].to_numpy() - F0[2]) ** 2)) / W_f, rel=1e-12)
    assert r.metrics["tire_load_r"] == pytest.approx(
        np.sqrt(np.mean((F["F_tr"].to_numpy() - F0[3]) ** 2)) / W_r, rel=1e-12)


def test_travel_is_the_largest_deflection_from_static_after_t_start():
    """Truth: the deflections of the spec's section 1 from the states, by hand, small-angle
    and exact, over the samples at t >= rms_t_start only."""
    p = nominal()
    for kinematics, s in (("small-angle", lambda phi: phi), ("exact", np.sin)):
        r = analytic_model.simulate(p, analytic_model.Settings(
            kinematics=kinematics, gravity=True, rms_t_start=20.0))
        x_m, phi, x_f, x_r = (r.state(n) for n in ("x_m", "phi", "x_f", "x_r"))
        keep = r.time >= 20.0 - 1e-9
        assert r.metrics["travel_f"] == pytest.approx(
            np.max(np.abs(x_m - x_f - p.a * s(phi))[keep]), rel=1e-12)
        assert r.metrics["travel_r"] == pytest.approx(
            np.max(np.abs(x_m - x_r + p.b * s(phi))[keep]), rel=1e-12)
        whole = suspension_metrics(r)  # the whole record: the start-up's swing counts
        assert whole["travel_f"] >= r.metrics["travel_f"]
