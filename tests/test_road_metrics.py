"""Roads and ride-comfort metrics of the shared core (truths: the standards' formulas and tables)."""

import math

import numpy as np
import pytest
from scipy.signal import welch

from firetruck_core import nominal
from firetruck_core.metrics import metrics_of, rms, vdv, wk, wk_weighted
from firetruck_core.road import (ISO8608_GD0, ISO8608_N0, Drive, ProfileRoad, SineRoad,
                                 iso8608, parse_road, read_profile_csv)

# ISO 2631-1 Table 3, Wk (x 1000) at nominal one-third-octave frequencies
WK_TABLE = {0.5: 418, 1.0: 482, 2.0: 531, 4.0: 967, 8.0: 1036, 16.0: 768}


@pytest.mark.parametrize("f", sorted(WK_TABLE))
def test_wk_magnitude_matches_the_standard_table(f):
    # the table's 3 digits agree with the standard's formula to one unit of the last
    assert abs(wk(f)) * 1000 == pytest.approx(WK_TABLE[f], abs=1.0)


@pytest.mark.parametrize("f", [0.5, 2.0, 8.0, 16.0])
def test_weighted_sine_on_the_output_grid_has_rms_ratio_wk(f):
    """Truth: a steady sine of frequency f is scaled by |Wk(f)| (after the filter settles)."""
    t = np.arange(0, 60.0 + 1e-9, 0.01)
    a = np.sin(2 * math.pi * f * t)
    m = metrics_of(t, a, t_start=20.0)
    assert m["rms_wk"] / m["rms"] == pytest.approx(abs(wk(f)), rel=2e-3)
    assert m["crest_wk"] == pytest.approx(math.sqrt(2), rel=2e-3)  # a sine's crest factor


def test_vdv_of_a_sine_has_its_closed_form():
    """Truth: for a sin(w t) over whole periods, VDV = a (3 T / 8)**(1/4)."""
    t = np.arange(0, 10.0, 0.001)
    assert vdv(2.0 * np.sin(2 * math.pi * t), 0.001) == pytest.approx(2.0 * (3 * 10 / 8) ** 0.25,
                                                                       rel=1e-6)


def test_rms_of_a_tiny_response_does_not_underflow():
    tiny = np.array([1e-170, -2e-170, 3e-170])
    assert rms(tiny) == pytest.approx(math.sqrt(14 / 3) * 1e-170, rel=1e-12)
    assert rms(np.zeros(3)) == 0.0


def test_weighting_of_nothing_is_nothing():
    assert not np.any(wk_weighted(np.zeros(500), 0.01))


@pytest.mark.parametrize("road_class,seed", [("A", 1), ("C", 2), ("E", 3)])
def test_iso8608_profiles_have_the_class_psd(road_class, seed):
    """Truth: Gd(n) = Gd(n0) (n/n0)**-2: level and slope of the averaged PSD over the band."""
    road = iso8608(road_class, seed)
    n, psd = welch(road.z, fs=1 / road.spacing, nperseg=8192)
    band = (n >= 0.03) & (n <= 2.0)
    slope, intercept = np.polyfit(np.log(n[band] / ISO8608_N0), np.log(psd[band]), 1)
    assert slope == pytest.approx(-2.0, abs=0.1)
    assert math.exp(intercept) == pytest.approx(ISO8608_GD0[road_class], rel=0.15)


def test_iso8608_is_reproducible_from_its_seed():
    a, b, c = iso8608("C", 7), iso8608("C", 7), iso8608("C", 8)
    np.testing.assert_array_equal(a.z, b.z)
    assert not np.allclose(a.z, c.z)


def test_profile_of_a_sine_interpolates_the_sine(tmp_path):
    """Truth: the sine itself; a C2 cubic spline at 0.05 m on a 20 m wave is exact to ~1e-11 m."""
    sine = SineRoad(0.02, 20.0)
    s = np.arange(-10.0, 200.0, 0.05)
    path = tmp_path / "sine.csv"
    ProfileRoad(s[0], 0.05, sine.elevation(s)).to_csv(path)
    road = read_profile_csv(path)
    x = np.linspace(-5.0, 195.0, 10001)
    np.testing.assert_allclose(road.elevation(x), sine.elevation(x), atol=1e-10)
    np.testing.assert_allclose(road.slope(x), sine.slope(x), atol=1e-8)


def test_drive_on_a_profile_delays_the_rear_wheel_by_the_wheelbase():
    p = nominal()
    drive = Drive.of(p, road=iso8608("C", 1))
    drive.check_covers(50.0)
    t = np.linspace(1.0, 20.0, 50)
    u_f, _ = drive.front(t)
    u_r, _ = drive.rear(t + p.L / p.v_ms)
    np.testing.assert_allclose(u_r, u_f, atol=1e-12)


def test_a_run_that_drives_off_the_profile_is_refused():
    p = nominal()
    short = ProfileRoad(-10.0, 0.05, np.zeros(2000))  # up to 89.95 m
    with pytest.raises(ValueError, match="this run needs"):
        Drive.of(p, road=short).check_covers(50.0)


@pytest.mark.parametrize("text,message", [
    ("iso8608:Z", "expected sine, iso8608:CLASS"), ("bumpy", "expected sine"),
    ("csv:/no/such/file.csv", "cannot read road profile"),
])
def test_bad_roads_are_refused_by_name(text, message):
    with pytest.raises(ValueError, match=message):
        parse_road(text)


@pytest.mark.parametrize("content,message", [
    ("x,y\n0,0\n", "header distance_m,elevation_m"),
    ("distance_m,elevation_m\n0,0\n1,a\n", "two numbers"),
    ("distance_m,elevation_m\n0,0\n1,0\n3,0\n4,0\n", "uniform steps"),
    ("distance_m,elevation_m\n0,0\n", "at least 4 rows"),
])
def test_a_file_that_is_not_a_profile_is_refused(tmp_path, content, message):
    path = tmp_path / "p.csv"
    path.write_text(content)
    with pytest.raises(ValueError, match=message):
        read_profile_csv(path)


def test_non_utf8_and_non_regular_profiles_are_refused(tmp_path):
    path = tmp_path / "p.csv"
    path.write_bytes(b"distance_m,elevation_m\n\xff\xfe\n")
    with pytest.raises(ValueError, match="not UTF-8"):
        read_profile_csv(path)
    with pytest.raises(ValueError, match="not a regular file"):
        read_profile_csv(tmp_path)


def test_compiled_road_is_the_core_road():
    """Truth: the core's Drive (numpy) against the analytic model's compiled road lookup."""
    from analytic_model import equations

    p = nominal()
    road = iso8608("C", 1)
    q = equations.pack(p, road=road)
    drive = Drive.of(p, road=road)
    for t in (0.0, 0.3, 7.77, 49.9):
        u_f, du_f, u_r, du_r = equations.road(t, q)
        assert (u_f, du_f) == pytest.approx(tuple(map(float, drive.front(t))), abs=1e-15)
        assert (u_r, du_r) == pytest.approx(tuple(map(float, drive.rear(t))), abs=1e-15)


def test_generated_road_starts_level():
    road = iso8608("D", 3)
    s = np.linspace(-20.0, 0.0, 101)
    # the spline through the level samples rings a little ahead of the rise: below 1 um
    assert np.max(np.abs(road.elevation(s))) < 1e-6 and np.max(np.abs(road.slope(s))) < 1e-5


def test_a_csv_of_the_sine_road_gives_the_sine_response(tmp_path):
    """Truth: the sine road itself (spline error ~1e-11 m): same RMS to 1e-7 relative."""
    from analytic_model import Settings, simulate

    p = nominal()
    sine = SineRoad(p.A, p["lambda"])
    s = np.arange(-20.0, p.v_ms * 10.0 + 1.0, 0.05)
    path = tmp_path / "sine.csv"
    ProfileRoad(s[0], 0.05, sine.elevation(s)).to_csv(path)
    grid = __import__("firetruck_core").OutputGrid(t_end=10.0)
    # solved tightly, so that the comparison sees the road, not the solver (at the default
    # rtol 1e-9 the two step sequences alone differ by about 1e-7)
    tight = dict(grid=grid, rtol=1e-11, atol=1e-14)
    reference = simulate(p, Settings(**tight))
    from_csv = simulate(p, Settings(**tight, road=parse_road(f"csv:{path}")))
    assert from_csv.ok and from_csv.rms == pytest.approx(reference.rms, rel=1e-7)
    assert from_csv.metrics["rms_wk"] == pytest.approx(reference.metrics["rms_wk"], rel=1e-7)
