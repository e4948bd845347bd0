"""The quarter-car model pair (examples/quarter_car): each test against an independent truth.

Measured here (exudyn 1.13.6, DOP853 rtol 1e-10, RK44 h = 1 ms, 10 s records):
- linear limit, steady state 10-15 s: ODE 1e-11, MBS 4e-9 relative RMS error;
- ODE vs MBS, nominal and off-nominal: relative RMS difference 3e-9 .. 6e-8 at the
  points below (1e-6 at s = 0.6, outside these ranges, where the spring's slope is
  infinite at zero);
- MBS step halving 1 ms -> 0.5 ms: the RMS moves 1.5e-8 (relative) at the nominal point;
- the broken model (sprung mass 2 % heavy): 2.9e-2 from the ODE.
"""

import ast
import pickle
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
# The worktree's copy wins over an installed one (an editable install maps
# quarter_car -> examples/quarter_car once reinstalled).
sys.path.insert(0, str(ROOT / "examples"))

from quarter_car import broken, linear, mbs, ode, system  # noqa: E402

AGREEMENT = 1e-6  # relative RMS difference the ODE and the MBS must stay within
OFF_NOMINAL = [  # across the ranges a study would sweep (50 % .. 200 % of nominal)
    {"m_s": 200.0},
    {"m_u": 90.0},
    {"s": 2.4},
    {"d": 0.8},
    {"k_t": 100000.0},
    {"v": 30.0},
    {"A": 0.02, "lambda": 5.0},
]


@pytest.fixture(scope="module")
def ode_nominal():
    """The ODE's nominal run, shared by the tests that need it (0.5-1 s here)."""
    return ode.model({})


@pytest.mark.parametrize("point", [{}, {"m_s": 200.0, "lambda": 5.0, "k_t": 100000.0}])
def test_both_models_match_the_closed_form_linear_limit(point):
    """Truth: the closed-form steady state of the linear system (s = d = 1), a 2x2 complex
    solve (`quarter_car.linear`), owing nothing to either integrator.

    The record runs 15 s and the RMS starts at 10 s: the slowest free mode decays at
    2.24/s (nominal; 3.24/s at the second point), so the start-up transient left at 10 s
    is about 2e-10 of the response. Compared on the same samples (a finite record's RMS
    differs from omega**2 |X_s| / sqrt(2) by its leftover part-period)."""
    point = dict(point, **linear.LINEAR)
    for model in (ode.model, mbs.model):
        model = replace(model, t_end=15.0, rms_t_start=10.0)
        t, a_s = model.response(point)
        truth = linear.steady_acceleration(point, t)
        steady = t >= 10.0 - 1e-9
        assert model(point) == pytest.approx(system.rms(t, truth, 10.0), rel=1e-7), model
        assert np.max(np.abs(a_s - truth)[steady]) <= 1e-7 * np.max(np.abs(truth)), model


def test_closed_form_rms_is_the_amplitude_over_root_two():
    """Truth: the RMS of a sine over whole periods is its amplitude / sqrt(2); 0.6 s is
    9 periods of the 15 Hz road (v = 150 m/s, lambda = 10 m) sampled at 1 ms."""
    point = dict(linear.LINEAR, v=150.0)
    t = np.arange(600) * 1e-3
    assert system.rms(t, linear.steady_acceleration(point, t)) == \
        pytest.approx(linear.steady_rms(point), rel=1e-12)
    with pytest.raises(ValueError, match="linear limit"):
        linear.amplitudes({})  # the nominal exponents are not 1


@pytest.mark.parametrize("point", [{}] + OFF_NOMINAL, ids=lambda p: str(p) or "nominal")
def test_ode_and_mbs_agree(point, ode_nominal):
    """Truth: the other model. Two independent implementations of the same equations
    (scipy DOP853 at rtol 1e-10 on the hand-written ODE; Exudyn RK44 at h = 1 ms with its
    own force laws) must give the same RMS to AGREEMENT (1e-6; measured 3e-9 .. 6e-8) and
    the same series to 1e-5 of its peak."""
    rms_ode = ode_nominal if not point else ode.model(point)
    t, a_mbs = mbs.model.response(point)
    assert mbs.model(point) == pytest.approx(rms_ode, rel=AGREEMENT)
    if not point:  # the whole series, once
        t_ode, a_ode = ode.model.response(point)
        np.testing.assert_array_equal(t, t_ode)
        assert np.max(np.abs(a_mbs - a_ode)) <= 1e-5 * np.max(np.abs(a_ode))


def test_ode_and_mbs_agree_with_gravity():
    """Truth: the other model, with the gravity option (both start unloaded and settle onto
    the springs, so the start-up is a drop of several cm: a hard transient to agree on)."""
    assert replace(mbs.model, gravity=True)({}) == \
        pytest.approx(replace(ode.model, gravity=True)({}), rel=AGREEMENT)


def test_mbs_converges_as_its_step_is_halved():
    """Truth: self-convergence. Halving RK44's step (1 ms -> 0.5 ms -> 0.25 ms) moves the
    RMS less than 1e-7 relative (measured 1.5e-8, then 2.9e-9: falling)."""
    h = mbs.model.accuracy
    r1, r2, r4 = (mbs.model.with_accuracy(h / k)({}) for k in (1, 2, 4))
    assert abs(r2 - r1) < 1e-7 * r1
    assert abs(r4 - r2) < abs(r2 - r1)


def test_the_broken_model_is_caught(ode_nominal):
    """Truth: the ODE again, against a model with a planted error (sprung mass 2 % heavy):
    it must miss the agreement tolerance by far (measured 2.9e-2, i.e. 3e4 x AGREEMENT),
    though its parameters and settings are those of the real MBS."""
    assert broken.heavy_body.parameters == mbs.model.parameters
    assert broken.heavy_body.accuracy == mbs.model.accuracy
    relative = abs(broken.heavy_body({}) / ode_nominal - 1.0)
    assert relative > 100 * AGREEMENT
    assert relative == pytest.approx(2.9e-2, rel=0.2)


def test_both_models_have_the_same_parameters_and_units():
    """Truth: the table in quarter_car.system; both models show the same names, nominal
    values, units and output."""
    assert ode.model.parameters == mbs.model.parameters == system.NOMINAL
    assert ode.model.units == mbs.model.units == system.UNITS
    assert set(system.UNITS) == set(system.NOMINAL)
    for model in (ode.model, mbs.model, broken.heavy_body):
        assert (model.output, model.output_unit) == ("rms_a_s", "m/s^2")
        assert all(isinstance(v, float) for v in model.parameters.values())
    ode.model.parameters["m_s"] = -1.0  # a copy: the model's nominal stays
    assert ode.model.parameters["m_s"] == system.NOMINAL["m_s"]


def test_models_pickle_by_value_and_class_reference():
    """Truth: pickle's round trip (what process-pool and Dask workers receive): the same
    class and fields back, and the MBS copy computes the same RMS bit for bit."""
    for model in (ode.model, mbs.model, broken.heavy_body, mbs.model.with_accuracy(5e-4),
                  ode.model.with_accuracy(1e-12)):
        copy = pickle.loads(pickle.dumps(model))
        assert type(copy) is type(model) and copy == model
    copy = pickle.loads(pickle.dumps(broken.heavy_body))
    assert copy({"v": 30.0}) == broken.heavy_body({"v": 30.0})


def test_accuracy_settings_and_bad_points():
    """Truth: the protocol's contract: `with_accuracy` gives a new object of the same class
    with that setting (the original unchanged); bad points raise, never return a number."""
    assert ode.model.with_accuracy(1e-12).accuracy == 1e-12 and ode.model.accuracy == 1e-10
    tighter = broken.heavy_body.with_accuracy(5e-4)
    assert type(tighter) is broken.HeavyBody and tighter.accuracy == 5e-4
    for bad in ({"m_s": 0.0}, {"k_x": 1.0}, {"v": float("nan")}):
        with pytest.raises(ValueError):
            mbs.model(bad)
    with pytest.raises(ValueError, match="divide"):
        mbs.model.with_accuracy(3e-3)({})


def test_the_models_are_independent_of_the_truck_and_of_each_other():
    """Truth: the source. quarter_car imports none of the truck's packages, and the MBS
    does not import the ODE (nor the reverse): their force laws are written twice."""
    def imported(path):
        names = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                names.add("." * node.level + (node.module or ""))
        return names

    package = ROOT / "examples" / "quarter_car"
    truck = {"firetruck_core", "analytic_model", "mbs_model", "compare"}
    for path in package.glob("*.py"):
        assert not {n.lstrip(".").split(".")[0] for n in imported(path)
                    if not n.startswith(".")} & truck, path.name
    assert not {".ode", "quarter_car.ode"} & imported(package / "mbs.py")
    assert not {".mbs", "quarter_car.mbs"} & imported(package / "ode.py")
