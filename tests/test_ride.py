"""The ride-comfort page (compare.ride, `python -m compare ride`)."""

import json
import math
import subprocess
import sys

import pytest

from compare.studies import ride
from firetruck_core.metrics import comfort

LINEAR = {name: 1.0 for name in ("s_fs", "s_rs", "s_ft", "s_rt", "d_fs", "d_rs")}


def test_a_linear_truck_on_the_next_class_feels_twice_the_acceleration():
    """Truth: one class up multiplies the displacement PSD by 4, so the same seed gives the
    same profile times 2; a linear truck (small-angle kinematics, every exponent 1) answers
    with exactly twice the response, so every metric doubles."""
    runs = ride.comfort_runs(["analytic"], classes="AB", speeds=(40, 80), seeds=1, base=LINEAR)
    by = {(r["class"], r["v"]): r for r in runs}
    for v in (40, 80):
        for metric in ("rms", "rms_wk", "vdv_wk", "peak"):
            assert by[("B", v)][metric] / by[("A", v)][metric] == pytest.approx(2.0, rel=1e-6)


@pytest.mark.slow
def test_the_page_from_the_command_line(tmp_path):
    out = tmp_path / "ride"
    argv = [sys.executable, "-m", "compare", "ride", "--out", str(out), "--model", "analytic",
            "--classes", "AC", "--speeds", "40:80:40", "--seeds", "2", "--oat-levels",
            "50:150:50", "--quiet"]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    page = (out / ride.PAGE).read_text()
    data = json.loads((out / ride.DATA).read_text())
    assert (out / ride.SPEED_FIGURE).stat().st_size > 0
    assert (out / ride.RANKING_FIGURE).stat().st_size > 0
    # every cell of the table is the mean over the seeds of the stored runs
    for c in "AC":
        for v in (40, 80):
            values = [r["rms_wk"] for r in data["runs"] if (r["class"], r["v"]) == (c, v)]
            cell = data["comfort"]["rms_wk"]["analytic"][c][str(v)]
            assert len(values) == 2 and cell["mean"] == pytest.approx(sum(values) / 2, rel=1e-12)
            assert data["bands"]["analytic"][c][str(v)] == comfort(cell["mean"])
            assert f"{cell['mean']:.3g}" in page
    # the two OAT rankings rank the same 21 parameters (A and lambda belong to the sine)
    for output, x in data["oat"]["outputs"].items():
        rankings = [r["ranking"] for r in x["roads"].values()]
        assert sorted(rankings[0]) == sorted(rankings[1]) and len(rankings[0]) == 21
        assert "A" not in rankings[0] and "lambda" not in rankings[0]
        rho = x["correlation"]["spearman"]
        assert math.isfinite(rho) and -1 <= rho <= 1
        assert f"`{output}` Spearman {rho:.2f}" in page


@pytest.mark.parametrize("flag, value, message", [
    ("--classes", "AZ", "ISO 8608 classes A-H"),
    ("--speeds", "0:20:10", "'v'"),
    ("--speeds", "fast", "START:STOP:STEP"),
    ("--seeds", "0", "at least 1"),
    ("--oat-levels", "0:10:5", "levels"),
])
def test_bad_ride_options_are_one_line_exit_2(tmp_path, flag, value, message):
    done = subprocess.run([sys.executable, "-m", "compare", "ride", "--out", str(tmp_path),
                           flag, value], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert message in done.stderr and len(done.stderr.strip().splitlines()) == 1
