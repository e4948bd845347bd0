"""`python -m compare animate`: the picture follows the models' own kinematics and road."""

import math

import numpy as np
import pytest

from firetruck_core.files import WriteError
from PIL import Image

from compare.studies import animation

from compare import cli
from firetruck_core import Drive, OutputGrid, Response, STATE_NAMES, failed, nominal

K = 10.0  # exaggeration


def at_state(p, x_m=0.0, phi=0.0, x_f=0.0, x_r=0.0) -> Response:
    states = np.zeros((1, len(STATE_NAMES)))
    states[0, :4] = x_m, phi, x_f, x_r
    return Response(model="test", kinematics="exact", params=p, solver={}, status="ok",
                    time=np.zeros(1), body_acceleration=np.zeros(1), states=states, rms=0.0)


def vertical_extent(segment):
    (_, bottom), (_, top) = segment
    return top - bottom


def test_axles_are_drawn_to_scale_at_rest():
    p = nominal()
    shape = animation._picture(at_state(p), 0, p, K)
    for wheel, x in (("front wheel", p.a), ("rear wheel", -p.b)):
        centre = (shape[wheel].min(axis=0) + shape[wheel].max(axis=0)) / 2
        assert centre == pytest.approx([x, animation.WHEEL_RADIUS], abs=1e-12)
    # the body spans both axles
    assert shape["body"][:, 0].min() < -p.b and shape["body"][:, 0].max() > p.a


@pytest.mark.parametrize("x_m, phi, x_f, x_r", [(0.01, 0.0, 0.0, 0.0), (0.0, 0.02, 0.0, 0.0),
                                                (0.004, -0.015, 0.006, -0.003)])
def test_suspensions_stretch_by_the_models_deflections_times_k(x_m, phi, x_f, x_r):
    """Truth: the deflections of the model with exact kinematics (the MBS's),
    D_sf = x_m - a sin(phi) - x_f, D_sr = x_m + b sin(phi) - x_r, plus the second-order
    drop of the attachment point below the centre of mass, eta (cos(phi) - 1)."""
    p = nominal()
    rest = animation._picture(at_state(p), 0, p, K)
    moved = animation._picture(at_state(p, x_m, phi, x_f, x_r), 0, p, K)
    eta = animation.SPRING_TOP * (math.cos(phi) - 1.0)
    D_sf = x_m - p.a * math.sin(phi) - x_f
    D_sr = x_m + p.b * math.sin(phi) - x_r
    for name, D in (("front spring", D_sf), ("rear spring", D_sr)):
        stretch = vertical_extent(moved[name]) - vertical_extent(rest[name])
        assert stretch == pytest.approx(K * (D + eta), abs=1e-12)


def test_the_road_under_the_wheels_is_the_models_road():
    """Truth: firetruck_core.Drive, the road both models drive on (rear delayed by L/v)."""
    p = nominal()
    drive = Drive.of(p)
    t = np.array([0.0, 0.13, 1.7, 12.25])
    for x, (u, _) in ((p.a, drive.front(t)), (-p.b, drive.rear(t))):
        drawn = [animation._road(p, ti, np.array([x]), K)[0] for ti in t]
        assert drawn == pytest.approx(K * u, abs=1e-15)


def test_cli_writes_a_gif_of_both_models(tmp_path, capsys):
    out = tmp_path / "truck.gif"
    assert cli.main(["animate", "--out", str(out), "--seconds", "1", "--fps", "5"]) == 0
    assert "wrote" in capsys.readouterr().out
    with Image.open(out) as gif:
        assert gif.format == "GIF" and gif.n_frames == 6  # t = 0, 0.2, ..., 1.0 s
        assert gif.info["duration"] == 200 and gif.info["loop"] == 0


@pytest.mark.parametrize("argv, message", [
    (["--fps", "0"], "fps"), (["--seconds", "-1"], "seconds"), (["--exaggerate", "1e9"],
                                                                 "exaggeration"),
    (["--seconds", "50", "--fps", "50"], "frames"), (["--set", "A=-1"], "'A'"),
])
def test_cli_refuses_bad_options_before_any_run(tmp_path, capsys, argv, message):
    out = tmp_path / "x.gif"
    assert cli.main(["animate", "--out", str(out), *argv]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1
    assert not out.exists()


def test_a_failed_run_is_exit_1_with_its_reason(tmp_path, capsys, monkeypatch):
    def simulate(model, params, **options):
        return failed(model, "exact", params, {}, "step budget exceeded (test)")

    monkeypatch.setattr(animation, "simulate", simulate)
    out = tmp_path / "x.gif"
    assert cli.main(["animate", "--out", str(out), "--seconds", "0.5"]) == cli.EXIT_FAILED
    err = capsys.readouterr().err
    assert "the analytic run failed: step budget exceeded (test)" in err
    assert not out.exists()


def test_run_both_covers_the_seconds_asked_for():
    ode, mbs = animation.run_both(nominal(), 0.35)
    assert ode.time[-1] == pytest.approx(0.35) and mbs.time.size == ode.time.size
    assert ode.kinematics == "small-angle" and mbs.kinematics == "exact"
    assert OutputGrid(t_end=0.35).n_samples == ode.time.size


def test_a_write_that_fails_leaves_no_file(tmp_path, monkeypatch):
    import os

    def full_disk(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", full_disk)
    with pytest.raises(WriteError, match="No space left on device"):
        animation.write_gif([np.zeros((8, 8, 3), dtype=np.uint8)] * 2, tmp_path / "x.gif", 5)
    assert list(tmp_path.iterdir()) == []  # neither the GIF nor a temporary file
