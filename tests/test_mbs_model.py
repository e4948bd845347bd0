"""The Exudyn multibody model against the analytic model (exact kinematics, tight solve).

Tolerances of the issue: RMS within 1e-6 (relative), acceleration series within 1e-4 m/s^2,
or the run is reported failed by the MBS accuracy check (never silently wrong).
"""

import math
from functools import lru_cache

import numpy as np
import pytest

import analytic_model
import mbs_model
from analytic_model import linear
from firetruck_core.parameters import EXPONENT_NAMES, NAMES, nominal
from firetruck_core.response import STATE_NAMES, OutputGrid

RMS_RTOL = 1e-6
SERIES_ATOL = 1e-4  # m/s^2


@lru_cache(maxsize=None)
def reference(changes=(), gravity=False, rear_road="as-written", t_end=50.0):
    """Analytic model, exact kinematics, solved tightly; cached for the whole session."""
    p = nominal().replace(dict(changes))
    return analytic_model.simulate(p, analytic_model.Settings(
        kinematics="exact", gravity=gravity, rear_road=rear_road, rtol=1e-10, atol=1e-13,
        grid=OutputGrid(t_end=t_end)))


def relative_rms_error(mbs, ref):
    return abs(mbs.rms - ref.rms) / ref.rms


def test_nominal_matches_the_analytic_model():
    ref = reference()
    r = mbs_model.simulate(nominal())
    assert r.status == "ok", r.reason
    assert r.model == "mbs" and r.kinematics == "exact"
    assert r.time.shape == (5001,) and np.array_equal(r.time, OutputGrid().times())
    assert r.states.shape == (5001, len(STATE_NAMES)) and r.body_acceleration.shape == (5001,)
    assert relative_rms_error(r, ref) <= RMS_RTOL
    assert np.max(np.abs(r.body_acceleration - ref.body_acceleration)) <= SERIES_ATOL
    # states in the order of STATE_NAMES (x_m, phi, x_f, x_r and rates)
    scale = np.max(np.abs(ref.states), axis=0)
    assert np.all(np.max(np.abs(r.states - ref.states), axis=0) <= 1e-3 * scale)
    assert r.solver["accuracy"]["passed"] and r.solver["exudyn_version"]
    assert r.solver["user_functions"] == "symbolic" and r.solver["method"] == "RK44"
    assert r.stats.steps > 0 and r.stats.function_evaluations > r.stats.steps
    assert r.stats.wall_s > 0


LEVELS = (0.1, 0.6, 1.5, 2.0)
# The exponents from 70 % up. Below, their runs leave the explicit path: at 10 % (0.11 ... 0.22)
# the force law's slope is infinite at zero and RK44 does not converge under step halving,
# and the tire exponents at 60 % (0.66) converge too slowly for 0.125 ms to reach 1e-6
# (measured: s_rt and s_ft refused). Those runs take the stiff path (DELTA continuation), at
# 15-27 s each; its agreement with the analytic model at the same DELTA, and that a run the
# explicit check refuses goes there, are tested in test_mbs_lowexp.py.
EXPONENT_LEVELS = (0.7, 1.5, 2.0)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_every_parameter_across_its_range(name):
    """At 10/60/150/200 % of nominal (exponents: 70/150/200 %): solved on the explicit path,
    accurately against the tight DOP853 reference."""
    p0 = nominal()
    for level in EXPONENT_LEVELS if name in EXPONENT_NAMES else LEVELS:
        changes = ((name, p0[name] * level),)
        r = mbs_model.simulate(p0.replace(dict(changes)))
        assert r.status == "ok" and r.solver["path"] == "explicit", (name, level, r.reason)
        ref = reference(changes)
        assert ref.ok, (name, level, ref.reason)
        error = relative_rms_error(r, ref)
        assert error <= RMS_RTOL, (name, level, error, r.solver["accuracy"])
        series = np.max(np.abs(r.body_acceleration - ref.body_acceleration))
        assert series <= SERIES_ATOL, (name, level, series)


# Points across parameters and ranges (one exponent, masses, geometry, road) where both paths
# must return a number.
SAMPLE = (("m", 0.3), ("m_f", 1.9), ("k_rs", 0.6), ("a", 0.5), ("s_rs", 1.7), ("lambda", 0.4),
          ("v", 1.8))


def test_default_matches_the_reference_path_on_a_sample():
    """The fast default and the previous default (1 ms, end-of-step accelerations) agree."""
    p0 = nominal()
    for name, level in SAMPLE:
        p = p0.replace({name: p0[name] * level})
        fast = mbs_model.simulate(p)
        slow = mbs_model.simulate(p, mbs_model.Settings(**mbs_model.REFERENCE))
        assert fast.ok and slow.ok, (name, level, fast.reason, slow.reason)
        assert slow.solver["step_size"] <= 1e-3 and fast.solver["end_of_step_accelerations"] is False
        assert abs(fast.rms - slow.rms) <= RMS_RTOL * slow.rms, (name, level, fast.rms, slow.rms)
        assert np.max(np.abs(fast.body_acceleration - slow.body_acceleration)) <= SERIES_ATOL


def test_linear_limit_matches_the_closed_form():
    p = linear.linearised(nominal())
    r = mbs_model.simulate(p)
    assert r.ok, r.reason
    omega = 2.0 * math.pi * p.v_ms / p["lambda"]
    assert math.exp(-linear.slowest_decay_rate(p) * 30.0) < 1e-6  # transient gone by 30 s
    keep = r.time >= 30.0
    t = r.time[keep]
    basis = np.column_stack([np.sin(omega * t), np.cos(omega * t)])
    (re, im), *_ = np.linalg.lstsq(basis, r.body_acceleration[keep], rcond=None)
    Z = linear.steady_state_body_acceleration(p)  # x_m'' = Im(Z exp(i omega t))
    fitted = complex(re, im)
    assert abs(abs(fitted) - abs(Z)) <= 1e-4 * abs(Z)
    assert abs(np.angle(fitted / Z)) <= 1e-4


def test_python_and_symbolic_user_functions_agree_to_round_off():
    # short record, all force-law branches: gravity pre-load and the delayed rear road
    p = nominal().replace(a=2.0, s_rs=1.6)
    options = dict(grid=OutputGrid(t_end=4.0), gravity=True, rear_road="zero-before-delay",
                   accuracy_check=False)
    sym = mbs_model.simulate(p, mbs_model.Settings(user_functions="symbolic", **options))
    py = mbs_model.simulate(p, mbs_model.Settings(user_functions="python", **options))
    assert sym.ok and py.ok
    assert py.solver["user_functions"] == "python"
    scale = np.max(np.abs(sym.body_acceleration))
    assert np.max(np.abs(sym.body_acceleration - py.body_acceleration)) <= 1e-12 * scale
    assert np.allclose(sym.states, py.states, rtol=0, atol=1e-13)


def test_gravity_option_matches_the_analytic_gravity_option():
    ref = reference(gravity=True)
    r = mbs_model.simulate(nominal(), mbs_model.Settings(gravity=True))
    assert r.ok, r.reason
    assert relative_rms_error(r, ref) <= RMS_RTOL
    assert np.max(np.abs(r.body_acceleration - ref.body_acceleration)) <= SERIES_ATOL


def test_rear_road_zero_before_delay_matches_the_analytic_option():
    # The reference path: the road's rate jumps at T_d, where fixed-step RK44 converges only
    # erratically (measured: at 1.25 ms the check passes after two halvings with 1.02e-6).
    ref = reference(rear_road="zero-before-delay", t_end=10.0)
    r = mbs_model.simulate(nominal(), mbs_model.Settings(rear_road="zero-before-delay",
                                                         grid=OutputGrid(t_end=10.0),
                                                         **mbs_model.REFERENCE))
    assert r.ok, r.reason
    assert relative_rms_error(r, ref) <= RMS_RTOL
    assert np.max(np.abs(r.body_acceleration - ref.body_acceleration)) <= SERIES_ATOL


def test_the_road_is_really_there():
    short = mbs_model.Settings(grid=OutputGrid(t_end=2.0), accuracy_check=False)
    flat = mbs_model.simulate(nominal().replace(A=0.0), short)
    rough = mbs_model.simulate(nominal(), short)
    assert flat.ok and rough.ok
    assert flat.rms == 0.0 and np.all(flat.states == 0.0)
    assert rough.rms > 0.05
    # the rear tire starts pre-deflected (u_r(0) != 0, the spec's road as written)
    assert rough.body_acceleration[1] != 0.0


def test_one_system_reparameterised_in_place():
    short = mbs_model.Settings(grid=OutputGrid(t_end=3.0), accuracy_check=False)
    system = mbs_model.truck("symbolic")
    n_objects = system.mbs.systemData.NumberOfObjects()
    first = mbs_model.simulate(nominal(), short)
    other = mbs_model.simulate(nominal().replace(m=3000.0, a=2.0, k_rs=2e5, s_fs=0.9), short)
    again = mbs_model.simulate(nominal(), short)
    assert mbs_model.truck("symbolic") is system
    assert system.mbs.systemData.NumberOfObjects() == n_objects
    assert other.rms != first.rms
    assert np.array_equal(first.body_acceleration, again.body_acceleration)


def test_failures_are_reported_not_raised():
    # a step budget too small for one run
    r = mbs_model.simulate(nominal(), mbs_model.Settings(max_steps=100))
    assert r.status == "failed" and r.rms is None and "step budget" in r.reason
    # an axle so light that the fixed step is unstable: non-finite, reported as failed
    r = mbs_model.simulate(nominal().replace(m_f=1e-3),
                           mbs_model.Settings(grid=OutputGrid(t_end=1.0)))
    assert r.status == "failed" and r.rms is None and r.body_acceleration is None
    assert r.reason


def test_a_step_that_is_unstable_is_halved_not_failed():
    # m_f at 1 % (3.1 kg): the 2.5 ms check run blows up, 1.25 ms against 0.625 ms passes
    changes = (("m_f", 3.1),)
    r = mbs_model.simulate(nominal().replace(dict(changes)))
    assert r.ok, r.reason
    assert r.solver["steps_tried"][:2] == [1.25e-3, 2.5e-3] and r.solver["step_size"] < 1.25e-3
    assert relative_rms_error(r, reference(changes)) <= RMS_RTOL


def test_an_unconverged_run_is_flagged_by_the_accuracy_check():
    # with no room to refine and an impossible tolerance, the check must refuse the number
    r = mbs_model.simulate(nominal(), mbs_model.Settings(
        grid=OutputGrid(t_end=2.0), accuracy=1e-15, atol=1e-16, max_refinements=0))
    assert r.status == "failed" and r.rms is None
    assert "accuracy check" in r.reason and r.solver["accuracy"]["passed"] is False


@pytest.mark.parametrize("option,value,words", [
    ("rear_road", "never", "rear_road"),
    ("user_functions", "fortran", "user_functions"),
    ("method", "DOP853", "method"),
    ("step_size", 3e-3, "step_size"),
    ("step_size", -1.0, "step_size"),
    ("accuracy", 0.0, "accuracy"),
    ("atol", -1.0, "atol"),
    ("max_steps", 0, "max_steps"),
    ("max_wall_s", float("nan"), "max_wall_s"),
    ("rms_t_start", 60.0, "rms_t_start"),
    ("max_refinements", -1, "max_refinements"),
])
def test_meaningless_settings_are_rejected(option, value, words):
    with pytest.raises(ValueError, match=words):
        mbs_model.Settings(**{option: value})


def test_the_first_step_and_the_series_tolerance_follow_the_accuracy():
    default, study = mbs_model.Settings(), mbs_model.Settings(accuracy=1e-5)
    assert (default.step_size, default.series_atol, default.max_refinements) == (1.25e-3, 1e-4, 3)
    assert (study.step_size, study.series_atol, study.max_refinements) == (5e-3, 1e-3, 5)
    # given values win
    assert mbs_model.Settings(accuracy=1e-5, step_size=1e-3, series_atol=2e-4,
                              max_refinements=1).step_size == 1e-3


@pytest.mark.parametrize("name,level", [("m", 100), ("lambda", 5)])
def test_the_study_accuracy_estimate_covers_the_error(name, level):
    # Truth: the analytic model, exact kinematics, DOP853 at rtol 1e-10. At lambda 5 % the RMS
    # errors at 2.5 and 1.25 ms agree (8.7e-6, 1.2e-5, measured): the h-vs-2h change alone
    # (3e-6) would have passed a result 1.2e-5 off; the estimate's floor (the previous change
    # / 4) sends it on to a smaller step.
    p0 = nominal()
    p = p0.replace({name: p0[name] * level / 100})
    r = mbs_model.simulate(p, mbs_model.Settings(accuracy=1e-5, path="explicit"))
    assert r.ok, r.reason
    ref = analytic_model.simulate(p, analytic_model.Settings(kinematics="exact", rtol=1e-10,
                                                             atol=1e-13))
    assert ref.ok
    error = abs(r.rms - ref.rms) / ref.rms
    assert error <= r.error_estimate <= 1e-5
