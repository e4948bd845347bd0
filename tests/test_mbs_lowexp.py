"""The multibody model in the low-exponent region: linear core, stiff path, continuation.

Truths: the analytic model's own implementation of the linear core (analytic_model.equations
power_law, written independently of mbs_model's force laws), and the analytic model solved
tightly at the same DELTA (exact kinematics, scipy's Radau or DOP853), which shares no code
with Exudyn's integrators.
"""

import importlib
import math
from dataclasses import replace

import numpy as np
import pytest

import analytic_model
import mbs_model
from analytic_model.equations import power_law
from firetruck_core import OutputGrid, nominal
from mbs_model.simulate import DELTAS, SETTLED
from mbs_model.truck import _force_laws, _PythonOps, law_values

AGREEMENT = 1e-4  # relative RMS, MBS against the analytic model at the same DELTA (issue 12)
truck_module = importlib.import_module("mbs_model.truck")  # (mbs_model.truck is the function)


def analytic_at(p, delta, t_end, stiff=True):
    """The analytic model, exact kinematics, tight, with the linear core DELTA."""
    if stiff:
        settings = analytic_model.Settings(kinematics="exact", backend="scipy", method="Radau",
                                           linear_core=delta, rtol=1e-8, atol=1e-12,
                                           grid=OutputGrid(t_end=t_end))
    else:
        settings = analytic_model.Settings(kinematics="exact", linear_core=delta, rtol=1e-10,
                                           atol=1e-13, grid=OutputGrid(t_end=t_end))
    r = analytic_model.simulate(p, settings)
    assert r.ok, r.reason
    return r


def relative(a, b):
    return abs(a - b) / abs(b)


@pytest.mark.parametrize("delta", [1e-3, 1e-6])
def test_force_laws_with_a_core_are_the_analytic_power_law(delta):
    # exponents below 1 get the core (s_fs, d_rs, s_ft), the others are untouched
    p = nominal().replace(s_fs=0.3, d_rs=0.2, s_ft=0.5)
    P = law_values(p, False, "as-written", delta)
    front, rear, tire_front, _ = _force_laws(P, _PythonOps, False, False,
                                             cores=("s_fs", "d_rs", "s_ft"))
    values = [0.0, delta / 3, 0.999999 * delta, delta, 1.000001 * delta, 2 * delta, 0.05]
    for x in values + [-x for x in values]:
        for v in (0.0, 0.4 * delta, 3 * delta, -0.2):
            force = front(None, 0.0, 0, [0.0, x, 0.0], [0.0, v, 0.0], 0, 0, 0)[1]
            expected = power_law(p.k_fs, p.s_fs, x, delta) + power_law(p.c_fs, p.d_fs, v, delta)
            assert force == pytest.approx(expected, rel=1e-14, abs=1e-300), (x, v)
            force = rear(None, 0.0, 0, [0.0, x, 0.0], [0.0, v, 0.0], 0, 0, 0)[1]
            expected = power_law(p.k_rs, p.s_rs, x, delta) + power_law(p.c_rs, p.d_rs, v, delta)
            assert force == pytest.approx(expected, rel=1e-14, abs=1e-300), (x, v)
        # t = 0: no road under the front tire, D_tf = x
        force = tire_front(None, 0.0, 0, x, 0.0, 0, 0, 0)
        road_rate = p.A * 2 * math.pi * p.v_ms / p["lambda"]  # u_f'(0)
        expected = power_law(p.k_ft, p.s_ft, x, delta) - p.c_ft * road_rate
        assert force == pytest.approx(expected, rel=1e-12), x


def test_the_core_is_changed_in_place_without_a_rebuild():
    short = mbs_model.Settings(grid=OutputGrid(t_end=1.0), accuracy_check=False, path="explicit")
    p = nominal().replace(s_rt=0.55, d_fs=0.66)
    system = mbs_model.truck("symbolic", cores=("s_rt", "d_fs"))
    n_objects = system.mbs.systemData.NumberOfObjects()
    wide = mbs_model.simulate(p, replace(short, linear_core=1e-2))
    narrow = mbs_model.simulate(p, replace(short, linear_core=1e-3))
    again = mbs_model.simulate(p, replace(short, linear_core=1e-2))
    assert wide.ok and narrow.ok and again.ok
    assert mbs_model.truck("symbolic", cores=("s_rt", "d_fs")) is system
    assert system.mbs.systemData.NumberOfObjects() == n_objects
    assert wide.rms != narrow.rms and wide.rms == again.rms
    # a system without the core on every law with an exponent below 1 refuses one
    for cores in ((), ("s_rt",)):
        partial = mbs_model.truck("symbolic", cores=cores)
        partial.set_parameters(p)
        with pytest.raises(ValueError, match="d_fs have no linear core"):
            partial.set_linear_core(1e-3)


def test_symbolic_and_python_laws_with_a_core_agree_to_round_off():
    p = nominal().replace(s_fs=0.5, d_rs=0.7)
    options = dict(grid=OutputGrid(t_end=2.0), accuracy_check=False, path="explicit",
                   linear_core=1e-3, gravity=True)
    sym = mbs_model.simulate(p, mbs_model.Settings(user_functions="symbolic", **options))
    py = mbs_model.simulate(p, mbs_model.Settings(user_functions="python", **options))
    assert sym.ok and py.ok
    scale = np.max(np.abs(sym.body_acceleration))
    assert np.max(np.abs(sym.body_acceleration - py.body_acceleration)) <= 1e-12 * scale


def test_a_fixed_core_gives_the_analytic_models_rms():
    # A wide core (1e-3 m, m/s) keeps both models non-stiff: RK44 against DOP853 at rtol 1e-10.
    p = nominal().replace(s_fs=0.8, d_fs=0.66)
    settings = mbs_model.Settings(grid=OutputGrid(t_end=10.0), linear_core=1e-3, path="explicit")
    r = mbs_model.simulate(p, settings)
    assert r.ok, r.reason
    ref = analytic_at(p, 1e-3, 10.0, stiff=False)
    assert relative(r.rms, ref.rms) <= 1e-6
    assert np.max(np.abs(r.body_acceleration - ref.body_acceleration)) <= 1e-4
    # the core matters at this tolerance: without it the analytic RMS is different
    assert relative(analytic_at(p, 0.0, 10.0, stiff=False).rms, ref.rms) > 100 * 1e-6
    assert r.error_estimate == r.solver["accuracy"]["rms_estimate_rel"] <= 1e-6


def test_a_stiff_damper_agrees_with_the_analytic_model_at_the_same_delta():
    # d_rs at 5 % of nominal: the core's damper slope is 9e9 N s/m at DELTA = 1e-6
    p = nominal().replace(d_rs=0.11)
    r = mbs_model.simulate(p, mbs_model.Settings(grid=OutputGrid(t_end=5.0), linear_core=1e-6))
    assert r.ok, r.reason
    assert r.solver["path"] == "stiff" and r.solver["method"] == "trapezoidal"
    assert r.solver["linear_core"] == 1e-6 and r.solver["continuation"].startswith("fixed")
    assert relative(r.rms, analytic_at(p, 1e-6, 5.0).rms) <= AGREEMENT
    assert 0 < r.error_estimate == r.solver["error_parts"]["step"]


def test_a_stiff_spring_agrees_with_the_analytic_model_at_the_same_delta():
    # s_fs at 30 %: the core's spring oscillates at 2.3e3 rad/s at DELTA = 1e-6, RK44 resolves
    # it (first step 0.25 ms); an oscillation, not a stiff decay: the explicit DOP853 is the
    # cheap reference here
    p = nominal().replace(s_fs=0.39)
    r = mbs_model.simulate(p, mbs_model.Settings(grid=OutputGrid(t_end=5.0), linear_core=1e-6))
    assert r.ok, r.reason
    assert r.solver["path"] == "stiff" and r.solver["method"] == "RK44"
    assert r.solver["levels"][0]["step_size"] == mbs_model.Settings().stiff_step / 2
    assert relative(r.rms, analytic_at(p, 1e-6, 5.0, stiff=False).rms) <= AGREEMENT


def test_the_continuation_is_recorded_and_bounds_its_error():
    p = nominal().replace(d_fs=0.22)
    r = mbs_model.simulate(p, mbs_model.Settings(grid=OutputGrid(t_end=5.0)))
    assert r.ok, r.reason
    s = r.solver
    assert s["path"] == "stiff" and "0.22 < 0.6" in s["path_reason"]
    assert s["continuation"] == "DELTA -> 0" and s["cores"] == ["d_fs"]
    deltas = [level["delta"] for level in s["levels"]]
    assert deltas == list(DELTAS["trapezoidal"][:len(deltas)])
    assert len(deltas) >= 3 and s["linear_core"] == deltas[-1]
    values = [level["rms"] for level in s["levels"]]
    changes = [abs(b - a) / b for a, b in zip(values, values[1:])]
    assert changes[-1] < changes[0]  # RMS(DELTA) settles
    assert r.error_estimate == pytest.approx(s["error_parts"]["delta"] + s["error_parts"]["step"])
    assert s["error_parts"]["delta"] >= changes[-1] and s["step_check"]
    finest = s["step_check"][-1]
    assert r.rms == finest["rms"] and s["step_size"] == finest["step_size"]


def test_a_continuation_without_a_bound_is_failed():
    # a step budget that leaves room for one DELTA level only
    p = nominal().replace(d_fs=0.22)
    r = mbs_model.simulate(p, mbs_model.Settings(grid=OutputGrid(t_end=1.0), max_steps=7000))
    assert r.status == "failed" and r.rms is None and r.error_estimate is None
    assert "without a bound" in r.reason and "step budget" in r.reason


def test_a_run_the_explicit_check_refuses_goes_to_the_stiff_path():
    # an accuracy RK44 cannot reach after one halving on a 2 s record
    tight = dict(grid=OutputGrid(t_end=2.0), accuracy=1e-10, max_refinements=1)
    r = mbs_model.simulate(nominal(), mbs_model.Settings(**tight))
    assert r.ok, r.reason
    s = r.solver
    assert s["path"] == "stiff" and s["path_reason"].startswith("the explicit path failed")
    assert s["explicit_attempt"]["steps_tried"] == [1.25e-3, 2.5e-3, 6.25e-4]
    assert s["levels"][0]["from"] == "the explicit path's finest run"
    assert s["step_size"] < 6.25e-4 and r.error_estimate > 1e-10  # ok, with its larger estimate
    # asked for the explicit path only: the refusal stands
    only = mbs_model.simulate(nominal(), mbs_model.Settings(path="explicit", **tight))
    assert only.status == "failed" and "accuracy check failed" in only.reason


def _interrupt():
    raise KeyboardInterrupt


def _interrupt_inside_exudyn():  # what Exudyn raises on Ctrl-C during a solve (measured)
    raise SystemError("SolveSteps returned a result with an exception set") from KeyboardInterrupt()


@pytest.mark.parametrize("interrupt", [_interrupt, _interrupt_inside_exudyn])
def test_an_interrupt_in_the_implicit_solve_propagates(monkeypatch, interrupt):
    real = truck_module.exu.MainSolverImplicitSecondOrder

    class Interrupted:
        def __init__(self):
            self.solver, self.calls = real(), 0

        def SolveSteps(self, mbs, settings):
            self.calls += 1
            if self.calls == 3:
                interrupt()
            return self.solver.SolveSteps(mbs, settings)

        def __getattr__(self, name):
            return getattr(self.solver, name)

    monkeypatch.setattr(truck_module.exu, "MainSolverImplicitSecondOrder", Interrupted)
    with pytest.raises(KeyboardInterrupt):
        mbs_model.simulate(nominal().replace(d_rs=0.11),
                           mbs_model.Settings(grid=OutputGrid(t_end=1.0)))


@pytest.mark.parametrize("option,value,words", [
    ("path", "implicit", "path"),
    ("linear_core", -1e-6, "linear_core"),
    ("linear_core", 0.1, "linear_core"),
    ("stiff_step", 3e-3, "stiff_step"),
    ("stiff_refinements", 11, "stiff_refinements"),
    ("accuracy", 1.0, "accuracy"),
    ("accuracy_check", False, "accuracy_check"),
])
def test_meaningless_stiff_settings_are_rejected(option, value, words):
    with pytest.raises(ValueError, match=words):
        mbs_model.Settings(**{"path": "stiff", option: value})


def test_a_wandering_delta_limit_gets_the_range_of_its_levels_as_error_bar():
    # The RMS of the levels DELTA = 1e-3 .. 1e-6 measured at s_rs = 0.0725 (5 %): their
    # differences fall, then rise again (an ill-conditioned limit); the last one was 5.0e-2
    # off the analytic model at the same DELTA, far beyond the last differences (7.2e-3): the
    # bar is the range of all levels
    from mbs_model.simulate import _delta_error, _wandering
    values = [0.8087391973, 0.7905937515, 0.7928032879, 0.7871419574]
    assert _wandering(values)
    error, verdict = _delta_error(values, 1e-5, True)
    assert error == pytest.approx((values[0] - values[-1]) / values[-1])
    assert "wandering" in verdict and "ill-conditioned" in verdict
    # a falling sequence (d_rs = 0.11, measured) keeps the last difference as its bound
    falling = [0.5038202799, 0.5049617717, 0.5050079151, 0.5050100586]
    assert not _wandering(falling)
    error, _ = _delta_error(falling, 1e-5, True)
    assert error == pytest.approx(abs(falling[-1] - falling[-2]) / falling[-1])
    # a growing one has no bound
    assert _delta_error([0.70, 0.71, 0.74], 1e-5, True)[0] is None


def test_the_stiff_step_check_starts_against_twice_the_step():
    # d_fs at 10 %: the last DELTA's run at h is compared with one at 2h first (half its cost)
    p = nominal().replace(d_fs=0.22)
    r = mbs_model.simulate(p, mbs_model.Settings(grid=OutputGrid(t_end=2.0), accuracy=1e-5))
    assert r.ok, r.reason
    s = r.solver
    first = s["step_check"][0]
    assert first["step_size"] == s["levels"][-1]["step_size"]
    assert first["compared_with"] == 2 * first["step_size"]
    assert all(c["series_spread_rel"] >= 0 for c in s["step_check"])
    # each estimate is at least the change before it / 4 (HALVING_FALL)
    for before, after in zip(s["step_check"], s["step_check"][1:]):
        assert after["rms_estimate_rel"] >= before["rms_change_rel"] / 4


def test_on_spring_cores_the_series_spread_is_the_step_error_bar():
    # The check measured at s_ft = 0.055 (5 %), DELTA 1e-5, RK44 at 62.5 us against 125 us:
    # RMS change 5.6e-5, series spread 1.0e-3; the analytic model at that DELTA was 2.3e-4
    # away, so the change alone is no bar there, the spread is
    from mbs_model.simulate import NON_ASYMPTOTIC, _step_error
    checks = [{"rms_estimate_rel": 5.6e-5, "series_spread_rel": 1.0e-3}]
    error, verdict = _step_error([], checks, 1e-4, spring_cores=True)
    assert error == 1.0e-3 >= 2.3e-4 and "spring cores" in verdict
    # elsewhere (damper cores: the trapezoidal rule converges under halving) the change
    # stands, unless the series are outside the asymptotic range
    assert _step_error([], checks, 1e-4, spring_cores=False)[0] == 5.6e-5
    wild = [{"rms_estimate_rel": 5.6e-5, "series_spread_rel": 2 * NON_ASYMPTOTIC}]
    assert _step_error([], wild, 1e-4, spring_cores=False)[0] == 2 * NON_ASYMPTOTIC


def test_a_spring_core_sequence_that_stops_falling_is_bounded_by_its_range():
    # s_ft = 0.11 (10 %), measured: levels DELTA 1e-3, 1e-4, 1e-5 at steps 0.5, 0.25 and
    # 0.0625 ms; the differences grow (6.1e-5, 1.2e-4) from step noise: the run at 1e-5 is
    # 8.4e-5 off the analytic model at that DELTA (Radau, its own check), whose RMS changes
    # by 1.1e-4 from 1e-4 to 1e-5; the range (1.8e-4) is the DELTA bar
    from mbs_model.simulate import _delta_error
    values = [0.2850046, 0.2849871, 0.2849521]
    error, verdict = _delta_error(values, 1e-5, True, spring_cores=True)
    assert error == pytest.approx((values[0] - values[-1]) / values[-1])
    assert error >= 8.4e-5 and "different steps" in verdict
    # on damper cores (all levels at one step) the same growth has no bound
    assert _delta_error(values, 1e-5, True, spring_cores=False)[0] is None


def test_a_core_only_on_the_laws_below_one_changes_nothing():
    # the other laws' core is 0 (never taken), so leaving its test out of them is the same
    # arithmetic: bit-identical on a spring and on a damper core
    all_laws = tuple(n for _, n in truck_module.POWER_LAWS)
    for name, value, run in (("s_fs", 0.39, lambda s: s.run("RK44", 2.5e-4, 1.0, 0.01)),
                             ("d_rs", 0.22, lambda s: s.run_implicit(5e-4, 1.0, 0.01, 1e-6))):
        p = nominal().replace({name: value})
        results = []
        for cores in (all_laws, (name,)):
            system = truck_module.Truck("symbolic", cores=cores)
            system.set_parameters(p)
            system.set_linear_core(1e-6)
            results.append(run(system))
        assert np.array_equal(results[0][2], results[1][2]) and results[0][2].any()
        assert np.array_equal(results[0][1], results[1][1])


def test_a_spring_core_continuation_ends_where_its_delta_error_is_small_against_its_step_error():
    # s_rs at 40 % on 5 s: three levels, the DELTA error within a quarter of RK44's step error
    # against 2h (beyond the accuracy), so no further level (SETTLED)
    p = nominal().replace(s_rs=0.58)
    r = mbs_model.simulate(p, mbs_model.Settings(grid=OutputGrid(t_end=5.0), accuracy=1e-5))
    assert r.ok, r.reason
    assert "settled" in r.solver and len(r.solver["levels"]) == 3
    parts, delta = r.solver["error_parts"], r.solver["linear_core"]
    assert SETTLED * parts["delta"] <= parts["step"] and parts["step"] > 1e-5
    # the truths: the analytic model at the same DELTA (the step error) and at DELTA / 100
    # (with the DELTA error of the levels the continuation did not run)
    assert relative(r.rms, analytic_at(p, delta, 5.0, stiff=False).rms) <= parts["step"]
    assert relative(r.rms, analytic_at(p, delta / 100, 5.0, stiff=False).rms) <= r.error_estimate
