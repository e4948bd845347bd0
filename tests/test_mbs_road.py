"""The multibody model on every road of the core: ISO 8608 random and measured (CSV) profiles.

The profile enters the tire laws as a prescribed motion, its spline pieces under each wheel
kept in windows by a pre-step function (mbs_model/truck.py, `RoadWindows`). Truths:
- the analytic model with exact kinematics solved tightly (DOP853, rtol 1e-10, atol 1e-13)
  on the same road: relative RMS difference <= 1e-5 (issue 15's target);
- the sine road itself: a CSV sampled from it gives the sine road's response, to the
  spline's interpolation error (~1e-11 m at 0.05 m on a 20 m wave);
- firetruck_core.Drive (numpy): the road the tire laws see at any time.
"""

import csv
import json
import math

import numpy as np
import pytest

import analytic_model
import mbs_model
from compare import cli
from firetruck_core import Drive, OutputGrid, nominal
from firetruck_core.road import SineRoad, iso8608, parse_road, write_profile_csv
from mbs_model.truck import RoadWindows, _force_laws, _PythonOps, law_values, window_size

AGREEMENT = 1e-5  # relative, issue 15
T_END = 10.0


def analytic(p, road, **options):
    return analytic_model.simulate(p, analytic_model.Settings(
        kinematics="exact", road=road, rtol=1e-10, atol=1e-13, **options))


def differences(m, a):
    """(relative RMS difference, RMS of the series difference relative to the RMS)."""
    d = m.body_acceleration - a.body_acceleration
    return abs(m.rms - a.rms) / a.rms, math.sqrt(np.mean(d * d)) / a.rms


def test_tire_laws_read_the_core_road_at_any_time():
    """Truth: firetruck_core.Drive. The Python force laws (the same code the symbolic ones
    record) with the windows that the pre-step function sets for a step ending at t give the
    tire force of the core's u(t), u'(t), at the step's end and inside it."""
    p = nominal()
    road = iso8608("C", 1)
    drive = Drive.of(p, road=road)
    h = 2.5e-3
    P = law_values(p, False, "as-written", road=road)
    windows = RoadWindows(window_size(road, p.v_ms, h), P, symbolic=False)
    windows.set_road(road, p.v_ms, p.L)
    _, _, tire_front, tire_rear = _force_laws(P, _PythonOps, False, False, (), windows.size)
    windows.begin(h)
    for step in range(1, 12001):  # 30 s of steps; the laws checked on every 37th
        t = step * h
        windows.pre_step(None, t)
        if step % 37:
            continue
        for tau in (t - h, t - 0.5 * h, t):  # RK44's stage times of the step
            for law, (u, du), k, n, c in (
                    (tire_front, drive.front(tau), p.k_ft, p.s_ft, p.c_ft),
                    (tire_rear, drive.rear(tau), p.k_rt, p.s_rt, p.c_rt)):
                expected = k * np.sign(-u) * abs(u) ** n - c * du  # axle at rest at 0
                assert law(None, tau, 0, 0.0, 0.0, 0, 0, 0) == pytest.approx(
                    expected, rel=1e-12, abs=1e-9)


def both_models_agree(p, road):
    """The MBS and the analytic model (exact kinematics) on `road` over T_END: both ok, RMS
    and series within AGREEMENT; returns (mbs, analytic)."""
    grid = OutputGrid(t_end=T_END)
    m = mbs_model.simulate(p, mbs_model.Settings(road=road, grid=grid))
    a = analytic(p, road, grid=grid)
    assert m.ok and a.ok, (m.reason, a.reason)
    rms_diff, series_diff = differences(m, a)
    assert rms_diff <= AGREEMENT and series_diff <= AGREEMENT, (rms_diff, series_diff)
    return m, a


def test_iso8608_class_c_matches_the_analytic_model():
    m, a = both_models_agree(nominal(), parse_road("iso8608:C", 1))
    assert m.solver["road"] == "iso8608:C" and m.solver["road_seed"] == 1
    assert m.metrics["rms_wk"] == pytest.approx(a.metrics["rms_wk"], rel=AGREEMENT)


def test_a_csv_road_matches_the_analytic_model(tmp_path):
    """A measured profile at 0.01 m: a step of 2.5 ms at 50 km/h crosses up to 5 of its
    pieces, so the tire laws read it through a window of 8 (the general case)."""
    p = nominal()
    path = tmp_path / "measured.csv"
    iso8608("D", 3).to_csv(path, spacing=0.01)
    road = parse_road(f"csv:{path}")
    assert window_size(road.road(p), p.v_ms, 2.5e-3) == 8
    both_models_agree(p, road)


def test_a_csv_of_the_sine_road_gives_the_sine_response(tmp_path):
    """Truth: the sine road (the MBS's symbolic sine law); the spline through 0.05 m samples
    of the 20 m wave is exact to ~1e-11 m, so the responses agree to about 1e-10."""
    p = nominal()
    sine = SineRoad(p.A, p["lambda"])
    s = np.arange(-20.0, p.v_ms * T_END + 1.0, 0.05)
    path = tmp_path / "sine.csv"
    write_profile_csv(path, s, sine.elevation(s))
    grid = OutputGrid(t_end=T_END)
    reference = mbs_model.simulate(p, mbs_model.Settings(grid=grid))
    from_csv = mbs_model.simulate(p, mbs_model.Settings(grid=grid, road=parse_road(f"csv:{path}")))
    assert reference.ok and from_csv.ok
    assert from_csv.solver["steps_tried"] == reference.solver["steps_tried"]
    assert from_csv.rms == pytest.approx(reference.rms, rel=1e-8)
    np.testing.assert_allclose(from_csv.body_acceleration, reference.body_acceleration,
                               rtol=0, atol=1e-8)


def test_python_and_symbolic_user_functions_agree_on_a_profile():
    p = nominal()
    settings = dict(road=parse_road("iso8608:C", 2), grid=OutputGrid(t_end=2.0),
                    accuracy_check=False)
    symbolic = mbs_model.simulate(p, mbs_model.Settings(**settings))
    python = mbs_model.simulate(p, mbs_model.Settings(user_functions="python", **settings))
    assert symbolic.ok and python.ok
    np.testing.assert_allclose(python.body_acceleration, symbolic.body_acceleration,
                               rtol=0, atol=1e-12)


def test_gravity_and_the_delayed_rear_road_on_a_profile():
    """Truth: the analytic options on the same road (reference path of the MBS: the road's
    rate jumps at T_d with zero-before-delay, where RK44 converges erratically)."""
    p = nominal()
    road = parse_road("iso8608:C", 1)
    options = dict(grid=OutputGrid(t_end=4.0), gravity=True, rear_road="zero-before-delay")
    m = mbs_model.simulate(p, mbs_model.Settings(road=road, **options, **mbs_model.REFERENCE))
    a = analytic(p, road, **options)
    assert m.ok and a.ok, (m.reason, a.reason)
    rms_diff, series_diff = differences(m, a)
    assert rms_diff <= AGREEMENT and series_diff <= AGREEMENT, (rms_diff, series_diff)


def test_the_stiff_path_on_a_profile_road():
    """A damper exponent below 0.6: the MBS's implicit trapezoidal DELTA continuation against
    the analytic stiff path (Radau IIA continuation), both on the same random road."""
    p = nominal().replace(d_rs=0.4)
    road = parse_road("iso8608:C", 1)
    grid = OutputGrid(t_end=5.0)
    m = mbs_model.simulate(p, mbs_model.Settings(road=road, grid=grid))
    a = analytic_model.simulate(p, analytic_model.Settings(kinematics="exact", road=road,
                                                           grid=grid))
    assert m.ok and a.ok, (m.reason, a.reason)
    assert m.solver["path"] == "stiff" and m.solver["method"] == "trapezoidal"
    assert abs(m.rms - a.rms) / a.rms <= AGREEMENT


def test_bad_roads_are_refused_clearly(tmp_path):
    with pytest.raises(ValueError, match="road = 'iso8608:C' must be a firetruck_core.road.RoadSpec"):
        mbs_model.Settings(road="iso8608:C")
    # a profile that does not hold both wheels' paths: a failed run with the reason
    short = tmp_path / "short.csv"
    s = np.arange(-10.0, 100.0, 0.05)
    write_profile_csv(short, s, 0.01 * np.sin(s))
    r = mbs_model.simulate(nominal(), mbs_model.Settings(road=parse_road(f"csv:{short}")))
    assert r.status == "failed" and "this run needs -4.099..694.444 m" in r.reason
    # a system is built for one kind of road
    system = mbs_model.truck("python")
    with pytest.raises(ValueError, match="built for the sine road; got profile"):
        system.set_parameters(nominal(), False, "as-written", iso8608("C", 1))


@pytest.mark.parametrize("argv,message", [
    (["simulate", "--model", "mbs", "--road", "iso8608:Z"], "--road: road 'iso8608:Z'"),
    (["simulate", "--model", "mbs", "--road", "csv:/no/such.csv"], "cannot read road profile"),
])
def test_bad_road_on_the_mbs_command_line(capsys, argv, message):
    assert cli.main(argv) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_simulate_and_sweep_take_the_road_for_the_mbs(tmp_path, capsys):
    """--road reaches the MBS: simulate --model mbs, and a sweep of both models (the road is
    an option that changes what is simulated, so both must take it)."""
    assert cli.main(["simulate", "--model", "mbs", "--road", "iso8608:C", "--road-seed", "1",
                     "--accuracy", "1e-5", "--json"]) == cli.EXIT_OK
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "ok" and out["solver"]["road"] == "iso8608:C"
    assert out["solver"]["road_seed"] == 1
    store = tmp_path / "sweep"
    assert cli.main(["sweep", "--model", "both", "--kinematics", "exact", "--road",
                     "iso8608:C", "--road-seed", "1", "--params", "v", "--levels", "80:90:10",
                     "--quiet", "--out", str(store)]) == cli.EXIT_OK
    with open(store / "results.csv", newline="") as f:
        rows = {(r["model"], r["level_pct"]): r for r in csv.DictReader(f)}
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows.values())
    # each run within the sweep's accuracy (1e-5): together within a few times that
    for level in ("80", "90"):
        assert float(rows["mbs", level]["rms"]) == pytest.approx(
            float(rows["analytic", level]["rms"]), rel=5e-5)
