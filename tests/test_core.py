"""The shared core: road, statics, response (truths: closed forms and equilibrium)."""

import math

import matplotlib
import numpy as np
import pytest

from firetruck_core import G, Drive, SineRoad, nominal, static_forces
from analytic_model import Settings, simulate
from firetruck_core import OutputGrid

matplotlib.use("Agg")  # tests only: no display


def test_sine_drive_is_the_spec_road_in_time():
    """Truth: spec section 4, u_f = A sin(2 pi v/lambda t), u_r = A sin(2 pi v/lambda (t - L/v))."""
    p = nominal()
    drive = Drive.of(p)
    t = np.linspace(0.0, 5.0, 501)
    w = 2 * math.pi * p.v_ms / p["lambda"]
    u_f, du_f = drive.front(t)
    u_r, du_r = drive.rear(t)
    T_d = p.L / p.v_ms
    np.testing.assert_allclose(u_f, p.A * np.sin(w * t), atol=1e-15)
    np.testing.assert_allclose(du_f, p.A * w * np.cos(w * t), atol=1e-14)
    np.testing.assert_allclose(u_r, p.A * np.sin(w * (t - T_d)), atol=1e-15)
    np.testing.assert_allclose(du_r, p.A * w * np.cos(w * (t - T_d)), atol=1e-14)
    assert drive.omega == pytest.approx(w, rel=1e-15)
    assert drive.delay == pytest.approx(T_d, rel=1e-15)


def test_rear_road_zero_before_delay():
    drive = Drive.of(nominal(), "zero-before-delay")
    t = np.array([0.0, 0.5 * drive.delay, drive.delay, 2 * drive.delay])
    u_r, du_r = drive.rear(t)
    assert u_r[0] == u_r[1] == du_r[0] == du_r[1] == 0.0
    assert du_r[2] == pytest.approx(nominal().A * drive.omega)  # the road starts at T_d


def test_bad_rear_road_is_refused_by_name():
    with pytest.raises(ValueError, match="rear_road 'later'"):
        Drive(SineRoad(0.02, 20.0), 10.0, 4.0, "later")


def test_static_forces_balance_the_weight():
    """Truth: equilibrium of the body (forces and moments about its centre) and of each axle."""
    p = nominal()
    F_sf, F_sr, F_tf, F_tr = static_forces(p)
    assert -(F_sf + F_sr) == pytest.approx(p.m * G, rel=1e-14)  # body: springs carry m g
    assert p.a * F_sf == pytest.approx(p.b * F_sr, rel=1e-14)  # no pitch moment
    assert F_sf - F_tf == pytest.approx(p.m_f * G, rel=1e-14)  # front axle
    assert F_sr - F_tr == pytest.approx(p.m_r * G, rel=1e-14)  # rear axle


@pytest.fixture(scope="module")
def response():
    return simulate(nominal(), Settings(grid=OutputGrid(t_end=2.0)))


def test_response_to_pandas_labels_its_states(response):
    frame = response.to_pandas()
    assert list(frame.columns) == ["x_m", "phi", "x_f", "x_r", "x_m_dot", "phi_dot", "x_f_dot",
                                   "x_r_dot", "x_m_ddot"]
    assert frame.index.name == "time_s" and len(frame) == 201
    np.testing.assert_array_equal(frame["phi"].to_numpy(), response.states[:, 1])
    np.testing.assert_array_equal(frame["x_m_ddot"].to_numpy(), response.body_acceleration)
    np.testing.assert_array_equal(response.state("x_r"), response.states[:, 3])


def test_response_plot_draws_the_requested_series(response):
    ax = response.plot(("x_m_ddot", "phi"))
    lines = ax.get_lines()
    assert len(lines) == 2
    np.testing.assert_array_equal(lines[1].get_ydata(), response.states[:, 1])


def test_a_failed_response_has_no_series():
    r = simulate(nominal(), Settings(grid=OutputGrid(t_end=2.0), max_steps=3))
    assert not r.ok
    with pytest.raises(ValueError, match="no time series"):
        r.to_pandas()
    with pytest.raises(ValueError, match="unknown state 'z'"):
        simulate(nominal(), Settings(grid=OutputGrid(t_end=0.1))).state("z")
