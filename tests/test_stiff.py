"""The stiff path (compiled Radau IIA 5, analytic Jacobian, DELTA continuation) against
independent truths: finite differences, scipy's Radau, closed forms, the energy balance,
and the explicit path where both work."""

import math

import numpy as np
import pytest
from scipy.integrate import Radau

from analytic_model import Settings, simulate
from firetruck_core import OutputGrid, nominal
from analytic_model import equations, oscillator, stiff
from analytic_model.energy import energy_balance
from analytic_model.simulate import DELTAS, STIFF_BELOW

SHORT = OutputGrid(t_end=5.0)


def finite_difference_jacobian(rhs, t, y, steps):
    """Central differences, column by column."""
    J = np.empty((y.size, y.size))
    for j, h in enumerate(steps):
        up, down = y.copy(), y.copy()
        up[j] += h
        down[j] -= h
        J[:, j] = (rhs(t, up) - rhs(t, down)) / (2 * h)
    return J


def state_with_deflections(t, q, D, dD):
    """A state whose deflections (D_sf, D_sr, D_tf, D_tr) and rates are about D, dD
    (the small-angle inverse; with exact kinematics close enough)."""
    u_f, du_f, u_r, du_r = equations.road(t, q)
    a, b = q[equations.P_A_ARM], q[equations.P_B_ARM]
    D0 = q[equations.P_D0SF:equations.P_D0TR + 1]
    x_f = D[2] - D0[2] + u_f
    x_r = D[3] - D0[3] + u_r
    phi = ((D0[0] - D[0]) - (D0[1] - D[1]) - x_f + x_r) / (a + b)
    x_m = D[0] - D0[0] + x_f + a * phi
    v_f = dD[2] + du_f
    v_r = dD[3] + du_r
    w = (dD[1] - dD[0] + v_r - v_f) / (a + b)
    v_m = dD[0] + v_f + a * w
    return np.array([x_m, phi, x_f, x_r, v_m, w, v_f, v_r])


def truck_jacobian(t, y, q):
    J = np.empty((8, 8))
    equations.jacobian_into(t, y, q, J)
    return J


@pytest.mark.parametrize("kinematics", equations.KINEMATICS)
@pytest.mark.parametrize("gravity", [False, True])
def test_truck_jacobian_matches_finite_differences(kinematics, gravity):
    # Truth: central differences of the right-hand side. Exponents below 1 (with their
    # linear core), at 1 and above; states in the cores, outside them, and far away.
    delta = 1e-3
    p = nominal().replace(s_fs=0.4, d_fs=0.3, s_ft=0.6, d_rs=1.0)
    q = equations.pack(p, kinematics, gravity, linear_core=delta)
    rng = np.random.default_rng(7)
    checked_in_core = 0
    for trial in range(40):
        t = rng.uniform(0.0, 5.0)
        # (not exactly 0: an exponent in (1, 2) has a slope there that differences miss)
        if trial % 2:  # deflections and rates around the core width
            D = delta * rng.choice([-1, 1], 4) * rng.choice([0.3, 0.7, 1.6, 5.0, 40.0], 4)
            dD = delta * rng.choice([-1, 1], 4) * rng.choice([0.3, 0.7, 1.6, 5.0, 40.0], 4)
            y = state_with_deflections(t, q, D, dD)
            h = 1e-9 * np.ones(8)
        else:  # far from rest: a large pitch angle and rate exercise the exact kinematics
            y = rng.normal(scale=[2e-2, 0.2, 2e-2, 2e-2, 0.3, 1.0, 0.3, 0.3])
            h = 1e-8 * np.ones(8)
        values = np.abs(np.array(equations.deflections(t, y, q)[:8]))
        # skip states within the difference step of a kink at |x| = delta
        if np.any(np.abs(values - delta) < 10 * h[0]):
            continue
        checked_in_core += int(np.any(values < delta))
        J = truck_jacobian(t, y, q)
        J_fd = finite_difference_jacobian(lambda s, z: equations.rhs(s, z, q), t, y, h)
        scale = np.max(np.abs(J), axis=1, keepdims=True)
        assert np.all(np.abs(J - J_fd) <= 1e-6 * np.abs(J) + 1e-7 * scale), trial
    assert checked_in_core >= 10


def test_oscillator_jacobian_and_slopes():
    q = oscillator.pack(k=2.0, s=0.3, c=0.5, d=0.0, m=1.5, core=1e-4)
    for y in ([0.3, -0.2], [5e-5, 2e-5], [0.0, 0.0], [-2e-4, -0.7]):
        y = np.array(y)
        J = np.empty((2, 2))
        oscillator.jacobian_into(0.0, y, q, J)

        def f(t, z):
            out = np.empty(2)
            oscillator.rhs_into(t, z, q, out)
            return out

        J_fd = finite_difference_jacobian(f, 0.0, y, [1e-9, 1e-9])
        assert np.allclose(J, J_fd, rtol=1e-6, atol=1e-6), y
    # the slope at zero: infinite without a core below 1, k at 1, 0 above 1
    assert equations.power_law_slope(3.0, 0.5, 0.0, 0.0) == math.inf
    assert equations.power_law_slope(3.0, 1.0, 0.0, 0.0) == 3.0
    assert equations.power_law_slope(3.0, 1.5, 0.0, 0.0) == 0.0


def scipy_radau(q, t_grid, rtol, atol):
    """scipy's Radau driven from Python with the same rhs, Jacobian and first step:
    (solver, its step times, its states there, its dense output on t_grid)."""
    solver = Radau(lambda t, y: equations.rhs(t, y, q), 0.0, np.zeros(8), t_grid[-1], rtol=rtol,
                   atol=atol, jac=lambda t, y: truck_jacobian(t, y, q), first_step=1e-6)
    times, states = [0.0], [np.zeros(8)]
    Y = np.zeros((t_grid.size, 8))
    filled = 1
    while solver.status == "running":
        solver.step()
        times.append(solver.t)
        states.append(solver.y.copy())
        last = np.searchsorted(t_grid, solver.t, side="right")
        if last > filled:
            Y[filled:last] = solver.dense_output()(t_grid[filled:last]).T
            filled = last
    return solver, np.array(times), np.array(states), Y


def grid_rms(t_grid, Y, q):
    return math.sqrt(np.mean(equations.body_acceleration_series(t_grid, Y, q) ** 2))


def test_compiled_radau_takes_scipys_steps():
    # Truth: scipy's Radau, the algorithm this is a port of, with the same rhs and Jacobian.
    q = equations.pack(nominal().replace(d_rs=0.5, s_ft=0.7), linear_core=1e-5)
    rtol, atol = 1e-6, 1e-9
    t_grid = SHORT.times()
    solver, times, states, Y_scipy = scipy_radau(q, t_grid, rtol, atol)
    # The first steps, step for step: the compiled dense output at scipy's step times
    # is scipy's solution there, to round-off. (Later the two drift apart by the
    # round-off amplified through the step-size controller, as any two such solves.)
    Y, _, _, reason = stiff.integrate(stiff.TRUCK, q, times[:41], np.zeros(8), rtol, atol,
                                      10**6, 60.0)
    assert reason == ""
    assert np.allclose(Y, states[:41], rtol=1e-9, atol=1e-15)
    # The whole run: the same step, evaluation and LU counts to a few per cent, the same RMS.
    Y, stats, counts, reason = stiff.integrate(stiff.TRUCK, q, t_grid, np.zeros(8), rtol, atol,
                                               10**6, 60.0)
    assert reason == ""
    steps = times.size - 1
    assert abs(stats.steps - steps) <= 0.02 * steps
    assert abs(stats.function_evaluations - solver.nfev) <= 0.03 * solver.nfev
    assert abs(counts["lu_decompositions"] - solver.nlu) <= 0.05 * solver.nlu
    assert abs(grid_rms(t_grid, Y, q) / grid_rms(t_grid, Y_scipy, q) - 1) < 1e-7


def beta(x, y):
    return math.gamma(x) * math.gamma(y) / math.gamma(x + y)


@pytest.mark.parametrize("n", [0.2, 0.5])
def test_conservative_oscillator_period(n):
    # Truth: x'' = -sgn(x)|x|^n from x = A at rest has the period (energy integral, x = A u)
    #   T = 4 sqrt((n+1)/2) A^((1-n)/2) B(1/(n+1), 1/2) / (n+1).
    A = 1.0
    T = 4 * math.sqrt((n + 1) / 2) * A ** ((1 - n) / 2) * beta(1 / (n + 1), 0.5) / (n + 1)
    q = oscillator.pack(k=1.0, s=n, c=0.0, d=1.0, core=1e-9)
    dt = T / 2000
    t_grid = np.arange(int(10.25 * T / dt)) * dt
    Y, _, _, reason = stiff.integrate(stiff.OSCILLATOR, q, t_grid, np.array([A, 0.0]), 1e-11,
                                      1e-14, 10**7, 60.0)
    assert reason == ""
    x, v = Y[:, 0], Y[:, 1]
    # downward zero crossings, refined by one Newton step on x (v is nearly constant there)
    i = np.flatnonzero((x[:-1] > 0) & (x[1:] <= 0))
    crossings = t_grid[i] - x[i] / v[i]
    assert crossings.size == 10
    period = (crossings[-1] - crossings[0]) / (crossings.size - 1)
    assert abs(period / T - 1) < 1e-8
    # conservative: the amplitude is kept
    assert abs(np.max(np.abs(x[-2000:])) - A) < 1e-6


def test_coulomb_friction_decay():
    # Truth: m x'' + k x + F sgn(x') = 0 (damper exponent 0: a friction force F) loses 2F/k
    # of amplitude every half cycle, keeps the half period pi sqrt(m/k), and sticks for
    # good at the first turning point inside |x| < F/k.
    k, F = 1.0, 0.05
    x0 = 1.02  # turning points 1.02, 0.92, ..., 0.12, then 0.02 < F/k: stuck
    q = oscillator.pack(k=k, s=1.0, c=F, d=0.0, core=1e-10)
    dt = 1e-3
    t_grid = np.arange(int(40.0 / dt) + 1) * dt
    Y, _, _, reason = stiff.integrate(stiff.OSCILLATOR, q, t_grid, np.array([x0, 0.0]), 1e-10,
                                      1e-13, 10**7, 60.0)
    assert reason == ""
    x, v = Y[:, 0], Y[:, 1]
    # turning points: v changes sign; the parabola through the sample before gives x there
    i = np.flatnonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)
    acc = -(k * x[i] + F * np.sign(v[i]))
    turns = np.abs(x[i] - v[i] ** 2 / (2 * acc))
    times = t_grid[i] - v[i] / acc
    expected = x0 - 2 * F / k * np.arange(1, 11)
    assert turns.size == 10
    assert np.allclose(turns, expected, atol=1e-9)
    assert np.allclose(np.diff(times), math.pi, atol=1e-5)
    # stuck at the last turning point (its sign after ten half cycles is +), up to the
    # creep the linear core allows (|x'| < DELTA)
    assert abs(x[-1] - expected[-1]) < 1e-6 and np.all(np.abs(v[-5000:]) < 1e-10)


@pytest.mark.parametrize("kinematics,gravity", [("small-angle", False), ("exact", True)])
def test_energy_balance_with_the_core_on_the_stiff_path(kinematics, gravity):
    # Truth: road work = kinetic + stored + dissipated, integrated along the compiled Radau
    # solve; springs and dampers below 1 with their cores, exponents above 1 untouched.
    p = nominal().replace(s_rs=0.3, d_rs=0.2, d_fs=0.6, s_rt=0.8)
    e = energy_balance(p, kinematics, gravity, t_end=5.0, rtol=1e-10, atol=1e-13,
                       linear_core=1e-6, integrator="Radau")
    assert e.road_work.max() > 1.0
    assert e.relative_residual < 1e-8


def test_stiff_path_agrees_with_the_explicit_path_where_both_work():
    # Truth: the explicit DOP853 at a tight tolerance on the spec's model (no core); the
    # stiff path reaches the same limit by the DELTA continuation, within its estimate.
    p = nominal().replace(d_rs=0.7, s_rt=0.75, s_fs=0.65)
    grid = OutputGrid(t_end=10.0)
    explicit = simulate(p, Settings(grid=grid, path="explicit", rtol=1e-11, atol=1e-14))
    limit = simulate(p, Settings(grid=grid, path="stiff", accuracy=1e-6))
    assert explicit.ok and limit.ok and limit.solver["path"] == "stiff"
    assert limit.error_estimate <= 1e-6
    assert abs(limit.rms - explicit.rms) / explicit.rms <= limit.error_estimate + 1e-8


def test_default_path_above_the_threshold_is_the_explicit_one_unchanged():
    p = nominal().replace(d_rs=STIFF_BELOW)
    auto = simulate(p, Settings(grid=SHORT))
    explicit = simulate(p, Settings(grid=SHORT, path="explicit"))
    assert auto.solver["path"] == "explicit" and auto.rms == explicit.rms
    assert np.array_equal(auto.states, explicit.states)
    assert auto.error_estimate == auto.solver["error_estimate"] > 0


def test_auto_path_below_the_threshold_runs_the_continuation_and_records_it():
    p = nominal().replace(d_rs=0.9 * STIFF_BELOW)
    r = simulate(p, Settings(grid=SHORT, accuracy=1e-5))
    s = r.solver
    assert r.ok and s["path"] == "stiff" and s["method"] == "Radau IIA 5"
    deltas = [level["delta"] for level in s["levels"]]
    assert deltas == list(DELTAS[:len(deltas)]) and len(deltas) >= 3
    assert r.rms == s["levels"][-1]["rms"] and s["linear_core"] == deltas[-1]
    rms = np.array([level["rms"] for level in s["levels"]])
    d = np.abs(np.diff(rms)) / np.abs(rms[1:])
    assert r.error_estimate == s["error_estimate"] == max(d[-1], d[-2] / 10) <= 1e-5
    assert "converged" in s["verdict"]
    # the estimate is honest: one DELTA further changes the RMS by less than it
    tighter = simulate(p, Settings(grid=SHORT, accuracy=1e-5, linear_core=deltas[-1] / 10,
                                   path="stiff"))
    assert abs(tighter.rms - r.rms) / r.rms <= r.error_estimate


def test_continuation_verdicts():
    from analytic_model.simulate import _limit

    def levels(rms):
        return [{"delta": d, "rms": r} for d, r in zip(DELTAS, rms)]

    limit = 2.0
    linear = [limit * (1 + 10.0 ** -k) for k in range(1, 6)]  # differences ~1e-2, 1e-3, ...
    estimate, verdict = _limit(levels(linear), 1e-4, fixed=False)
    assert verdict.startswith("converged") and 1e-5 < estimate < 1e-4
    assert abs(linear[-1] - limit) / limit < estimate  # the estimate covers the error
    # a lucky last step earns no more than a tenfold drop
    estimate, _ = _limit(levels([1.0, 1.01, 1.0101, 1.010100001]), 1e-4, fixed=False)
    assert estimate == pytest.approx(1e-5, rel=0.02)
    # a band (floor or budget reached): bounded, ok with the looser estimate
    estimate, verdict = _limit(levels([1.0, 1.02, 1.01, 1.015]), 1e-5, fixed=False)
    assert verdict.startswith("not converged") and estimate == pytest.approx(0.005 / 1.015)
    # growing differences, or too few levels: no bound
    assert _limit(levels([1.0, 1.001, 1.011]), 1e-5, fixed=False)[0] is None
    assert _limit(levels([1.0, 1.001]), 1e-5, fixed=False)[0] is None


def test_explicit_path_that_crawls_falls_back_to_the_stiff_path():
    # An exponent above the threshold but a budget the explicit path cannot finish in:
    # the step rate, not the parameter, sends the run to the stiff path.
    p = nominal().replace(d_fs=0.5)
    budget = 3000
    assert not simulate(p, Settings(grid=SHORT, path="explicit", max_steps=budget)).ok
    r = simulate(p, Settings(grid=SHORT, max_steps=budget, accuracy=1e-3))
    assert r.ok and r.solver["path"] == "stiff"
    assert "explicit path stopped" in r.solver["path_reason"]


def test_fixed_linear_core_is_one_delta_with_a_tolerance_check():
    p = nominal().replace(d_rs=0.3)
    r = simulate(p, Settings(grid=SHORT, linear_core=1e-5))
    levels = r.solver["levels"]
    assert r.ok and r.solver["path"] == "stiff" and r.solver["linear_core"] == 1e-5
    assert [level["delta"] for level in levels] == [1e-5, 1e-5]
    assert levels[1]["rtol"] == levels[0]["rtol"] / 10
    assert r.error_estimate == abs(levels[1]["rms"] - levels[0]["rms"]) / levels[1]["rms"]


def test_continuation_that_cannot_bound_its_error_fails_with_the_delta_reached():
    r = simulate(nominal().replace(d_rs=0.2), Settings(grid=SHORT, max_steps=1500))
    assert r.status == "failed" and r.rms is None and r.error_estimate is None
    assert "DELTA" in r.reason and "level(s) solved" in r.reason and "step budget" in r.reason


def test_stiff_integrator_budgets_give_reasons():
    q = equations.pack(nominal().replace(s_ft=0.2), linear_core=1e-7)
    t_grid = OutputGrid().times()
    _, _, _, reason = stiff.integrate(stiff.TRUCK, q, t_grid, np.zeros(8), 1e-9, 1e-9, 2000, 60.0)
    assert reason.startswith("step budget exceeded")
    _, _, _, reason = stiff.integrate(stiff.TRUCK, q, t_grid, np.zeros(8), 1e-9, 1e-9, 10**8,
                                      1e-3, chunk_s=0.01)
    assert reason.startswith("wall-time budget exceeded")


@pytest.mark.parametrize("bad,match", [
    (dict(path="implicit"), "path"), (dict(accuracy=0.0), "accuracy"),
    (dict(accuracy=math.nan), "accuracy"), (dict(accuracy=0.5), "accuracy"),
    (dict(path="stiff", backend="scipy"), "backend 'numba'"),
])
def test_bad_stiff_settings_are_rejected(bad, match):
    with pytest.raises(ValueError, match=match):
        Settings(**bad)
