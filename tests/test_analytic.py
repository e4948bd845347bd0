"""The reference ODE against independent truths: closed form, energy, convergence."""

import cmath
import math

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

from analytic_model import Settings, simulate
from firetruck_core import OutputGrid, nominal
from analytic_model import linear
from analytic_model.energy import energy_balance
from firetruck_core import static_deflections

TIGHT = dict(rtol=1e-11, atol=1e-14)


def fit_harmonic(t, x, omega):
    """Complex amplitude Z with x(t) ~ Im(Z exp(i omega t)), least squares."""
    basis = np.column_stack([np.sin(omega * t), np.cos(omega * t)])
    (re, im), *_ = np.linalg.lstsq(basis, x, rcond=None)
    return complex(re, im)


@pytest.mark.parametrize("changes", [{}, {"v": 80.0, "lambda": 10.0}, {"m": 3000.0, "k_rt": 5e5, "a": 2.0, "b": 1.0}])
def test_linear_limit_matches_closed_form_steady_state(changes):
    p = linear.linearised(nominal().replace(changes))
    # The transient must have died out far below 1e-6 by the fit window.
    t_fit = 35.0
    assert math.exp(-linear.slowest_decay_rate(p) * t_fit) < 1e-12
    r = simulate(p, Settings(**TIGHT))
    omega = 2 * math.pi * p.v_ms / p["lambda"]
    keep = r.time >= t_fit
    measured = fit_harmonic(r.time[keep], r.body_acceleration[keep], omega)
    expected = linear.steady_state_body_acceleration(p)
    assert abs(abs(measured) / abs(expected) - 1) < 1e-6
    assert abs(cmath.phase(measured / expected)) < 1e-6
    # and nothing but that harmonic is left
    residual = r.body_acceleration[keep] - (measured * np.exp(1j * omega * r.time[keep])).imag
    assert np.max(np.abs(residual)) < 1e-6 * abs(expected)


def test_linear_limit_with_gravity_preload_has_the_same_steady_state():
    # For linear springs the static pre-load cancels gravity exactly.
    p = linear.linearised(nominal())
    plain = simulate(p, Settings(**TIGHT))
    loaded = simulate(p, Settings(gravity=True, **TIGHT))
    assert np.max(np.abs(plain.body_acceleration - loaded.body_acceleration)) < 1e-7


@pytest.mark.parametrize("kinematics", ["small-angle", "exact"])
@pytest.mark.parametrize("gravity", [False, True])
def test_zero_amplitude_gives_zero_response(kinematics, gravity):
    r = simulate(nominal().replace(A=0), Settings(kinematics=kinematics, gravity=gravity,
                                                  grid=OutputGrid(t_end=5.0)))
    assert r.ok
    if gravity:
        # the static pre-load balances gravity up to round-off of forces ~1e5 N
        D0 = np.abs(static_deflections(nominal()))
        assert r.rms < 1e-9 and np.max(np.abs(r.states)) < 1e-8 * D0.max()
    else:
        assert r.rms == 0.0 and not np.any(r.states)


@pytest.mark.parametrize("kinematics", ["small-angle", "exact"])
@pytest.mark.parametrize("changes,gravity", [
    ({}, False), ({}, True),
    ({"s_rs": 0.8, "d_rs": 0.7, "s_ft": 1.6}, False),  # degressive spring, soft damper
    ({"c_fs": 0.0, "c_ft": 0.0, "v": 90.0}, True),
])
def test_energy_balance(kinematics, changes, gravity):
    e = energy_balance(nominal().replace(changes), kinematics, gravity, t_end=10.0)
    assert e.road_work.max() > 1.0  # the road really drives the truck
    assert e.relative_residual < 1e-8


def test_grid_and_body_acceleration_from_the_equations():
    r = simulate(nominal(), Settings(**TIGHT))
    assert r.ok and r.time.size == 5001 and r.time[0] == 0 and math.isclose(r.time[-1], 50.0)
    assert np.allclose(np.diff(r.time), 0.01)
    assert r.states.shape == (5001, 8) and np.all(r.states[0] == 0)
    # x_m'' from the equations integrates to the solved velocity (Simpson's error on the
    # 9 Hz axle hop at dt = 0.01 s is ~(omega dt)^4/180 ~ 6e-4; a wrong term would be O(1))
    v = cumulative_simpson(r.body_acceleration, x=r.time, initial=0.0)
    assert np.max(np.abs(v - r.states[:, 4])) < 5e-3 * np.max(np.abs(r.states[:, 4]))
    assert math.isclose(r.rms, math.sqrt(np.mean(r.body_acceleration ** 2)))
    assert r.stats.steps > 0 and r.stats.function_evaluations > r.stats.steps


@pytest.mark.parametrize("changes", [{}, {"s_rs": 0.8, "v": 70.0}, {"k_rt": 2e5, "gravity": True}])
def test_compiled_and_scipy_dop853_agree(changes):
    gravity = changes.pop("gravity", False) if changes else False
    p = nominal().replace(changes)
    compiled = simulate(p, Settings(gravity=gravity, rtol=1e-10, atol=1e-13))
    reference = simulate(p, Settings(gravity=gravity, backend="scipy", rtol=1e-10, atol=1e-13))
    assert compiled.solver["backend"] == "numba" and reference.solver["backend"] == "scipy"
    assert abs(compiled.rms - reference.rms) / reference.rms < 1e-8
    assert np.max(np.abs(compiled.body_acceleration - reference.body_acceleration)) < 1e-6
    # the same method and controller: the step counts nearly agree
    assert abs(compiled.stats.steps - reference.stats.steps) < 0.02 * reference.stats.steps


def test_compiled_backend_budgets_and_failures():
    r = simulate(nominal(), Settings(max_steps=50))
    assert r.status == "failed" and "step budget" in r.reason
    assert r.rms is None and r.body_acceleration is None
    r = simulate(nominal().replace(k_ft=1e9), Settings(rtol=1e-13, atol=1e-16, max_wall_s=1e-3))
    assert r.status == "failed" and "wall-time budget" in r.reason


def test_rms_converges_as_tolerance_tightens():
    p = nominal()
    loose = simulate(p, Settings(rtol=1e-10, atol=1e-13)).rms
    tight = simulate(p, Settings(rtol=1e-12, atol=1e-15)).rms
    assert abs(loose - tight) / tight < 1e-8


def test_small_angle_and_exact_differ_by_order_phi_squared():
    p = nominal()
    small = simulate(p, Settings(kinematics="small-angle", **TIGHT))
    exact = simulate(p, Settings(kinematics="exact", **TIGHT))
    # sin(phi) = phi (1 - phi^2/6), cos(phi) = 1 - phi^2/2: a relative change of order phi^2/2
    phi_max = np.max(np.abs(small.states[:, 1]))
    expected_order = phi_max ** 2 / 2
    difference = abs(small.rms - exact.rms) / exact.rms
    assert difference > 1e-9  # really nonzero, far above solver tolerance
    assert expected_order / 10 < difference < expected_order * 10


def test_rms_t_start_discards_the_transient():
    full = simulate(nominal(), Settings(grid=OutputGrid(t_end=10.0)))
    late = simulate(nominal(), Settings(grid=OutputGrid(t_end=10.0), rms_t_start=5.0))
    keep = full.time >= 5.0
    assert math.isclose(late.rms, math.sqrt(np.mean(full.body_acceleration[keep] ** 2)))


def test_rear_road_zero_before_delay_changes_only_the_start():
    # Truth: superposition in the linear limit. The two rear roads differ only before T_d,
    # so after T_d the difference of the responses is a free vibration of the truck: it
    # decays at least as fast as its slowest mode, and both runs end in the closed-form
    # steady state. The front road and the parameters are the same in both.
    p = linear.linearised(nominal())
    zero = simulate(p, Settings(rear_road="zero-before-delay", **TIGHT))
    written = simulate(p, Settings(**TIGHT))
    T_d, rate = p.L / p.v_ms, linear.slowest_decay_rate(p)
    diff = np.abs(zero.body_acceleration - written.body_acceleration)
    after = diff[zero.time >= T_d].max()
    # what changes: the start, by as much as the response itself
    assert diff[zero.time <= T_d].max() > 0.5 * np.max(np.abs(written.body_acceleration))
    # and how it dies out: within the slowest mode's envelope (factor 10 for the modes'
    # phases at T_d)
    for t in (2.0, 5.0, 10.0):
        assert diff[zero.time >= t].max() < 10 * after * math.exp(-rate * (t - T_d))
    # what does not change: the steady state, amplitude and phase
    omega = 2 * math.pi * p.v_ms / p["lambda"]
    expected = linear.steady_state_body_acceleration(p)
    late = zero.time >= 35.0
    for r in (zero, written):
        measured = fit_harmonic(r.time[late], r.body_acceleration[late], omega)
        assert abs(measured - expected) < 1e-6 * abs(expected)


def test_wall_budget_gives_failed_status_with_reason():
    # explicit RK23 on a very stiff tire at tight tolerance crawls; a tiny budget stops it
    r = simulate(nominal().replace(k_ft=1e9), Settings(method="RK23", backend="scipy", rtol=1e-12, atol=1e-15,
                                                        max_wall_s=0.05))
    assert r.status == "failed" and "wall-time budget" in r.reason and r.rms is None


@pytest.mark.parametrize("bad,match", [
    (dict(kinematics="large-angle"), "kinematics"), (dict(method="Euler"), "method"),
    (dict(rtol=0.0), "rtol"), (dict(atol=math.nan), "atol"), (dict(max_steps=0), "max_steps"),
    (dict(rtol=1e300), "rtol"), (dict(max_steps=10**30), "max_steps"),
    (dict(max_steps=2.5), "max_steps"),
    (dict(rms_t_start=60.0), "rms_t_start"), (dict(rear_road="never"), "rear_road"),
    (dict(backend="julia"), "backend"), (dict(method="Radau"), "backend 'scipy'"),
])
def test_bad_settings_are_rejected(bad, match):
    with pytest.raises(ValueError, match=match):
        Settings(**bad)


def test_bad_grid_is_rejected():
    with pytest.raises(ValueError, match="dt"):
        OutputGrid(t_end=1.0, dt=0.3)
    with pytest.raises(ValueError, match="t_end"):
        OutputGrid(t_end=-1.0)


def test_linear_core_energy_balance_and_continuity():
    from analytic_model.equations import power_law
    delta = 1e-4
    for n in (0.3, 0.8):
        inside, outside = power_law(2.0, n, delta * (1 - 1e-12), delta), power_law(2.0, n, delta, delta)
        assert abs(inside - outside) < 1e-9 * abs(outside)  # continuous at |x| = delta
    assert power_law(2.0, 1.3, 1e-6, delta) == 2.0 * 1e-6 ** 1.3  # exponents >= 1 untouched
    e = energy_balance(nominal().replace(s_rs=0.4, d_rs=0.5, s_rt=0.7), linear_core=delta)
    assert e.relative_residual < 1e-8


def test_linear_core_converges_to_the_spec_model():
    # exponent 0.5: slow but solvable without the core, so the core's model error is measurable
    p = nominal().replace(s_rt=0.5)
    spec = simulate(p, Settings(rtol=1e-10, atol=1e-13)).rms
    errors = [abs(simulate(p, Settings(linear_core=d)).rms - spec) / spec for d in (1e-4, 1e-6)]
    assert errors[1] < errors[0] / 10 and errors[1] < 1e-5
    with pytest.raises(ValueError, match="linear_core"):
        Settings(linear_core=-1e-6)


def test_explicit_rtol_follows_the_accuracy_unless_given():
    assert Settings().rtol == 1e-9  # simulate's default accuracy 1e-7: unchanged
    assert Settings(accuracy=1e-5).rtol == 3e-8  # the study accuracy
    assert Settings(accuracy=1e-6).rtol == pytest.approx(1e-6 / 300)
    assert Settings(accuracy=1e-2).rtol == 3e-8  # no looser than measured
    assert Settings(accuracy=1e-5, rtol=1e-10).rtol == 1e-10  # the user's rtol is kept


@pytest.mark.parametrize("name, level", [("m", 1), ("m", 4), ("c_rs", 18), ("lambda", 1),
                                         ("k_rt", 200), ("d_rs", 200), ("s_fs", 39),
                                         ("s_rs", 40), ("s_rt", 46)])
def test_explicit_path_at_the_study_accuracy_is_within_its_estimate(name, level):
    # Truth: the same equations solved tightly (compiled DOP853 at rtol 1e-12, itself held
    # to scipy's DOP853 above); the points are the worst of the measured sample, and
    # exponents just above the stiff path's threshold.
    p0 = nominal()
    p = p0.replace({name: p0[name] * level / 100})
    r = simulate(p, Settings(accuracy=1e-5))
    ref = simulate(p, Settings(rtol=1e-12, atol=1e-15, path="explicit", max_steps=10**8))
    assert r.ok and ref.ok and r.solver["path"] == "explicit" and r.solver["rtol"] == 3e-8
    assert abs(r.rms - ref.rms) / ref.rms <= r.error_estimate <= 1.2e-5
