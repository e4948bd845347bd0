"""The road on the command line: --road on simulate and sweep, and the road subcommand."""

import csv
import json

import pytest

from compare import cli
from compare.cli.study_commands import sweep_study


def simulate_json(capsys, *argv):
    assert cli.main(["simulate", "--json", "--set", "v=40", *argv]) == cli.EXIT_OK
    return json.loads(capsys.readouterr().out)


def test_a_written_profile_fed_back_gives_the_same_response(tmp_path, capsys):
    """Truth: the generated road itself (the file holds its samples on the same knots)."""
    path = tmp_path / "road.csv"
    assert cli.main(["road", "--road", "iso8608:C", "--road-seed", "3", "--length", "600",
                     "--out", str(path)]) == cli.EXIT_OK
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["distance_m", "elevation_m"]
    assert float(rows[2][0]) - float(rows[1][0]) == pytest.approx(0.05)
    assert float(rows[-1][0]) == pytest.approx(600.0)
    generated = simulate_json(capsys, "--road", "iso8608:C", "--road-seed", "3")
    from_file = simulate_json(capsys, "--road", f"csv:{path}")
    assert generated["solver"]["road"] == "iso8608:C" and generated["solver"]["road_seed"] == 3
    assert from_file["rms"] == pytest.approx(generated["rms"], rel=1e-6)
    assert set(from_file["metrics"]) == {"rms", "rms_wk", "vdv_wk", "crest_wk", "peak",
                                         "tire_load_f", "tire_load_r", "travel_f", "travel_r"}
    assert from_file["metrics"]["rms"] == from_file["rms"]


def test_seeds_give_different_roads(capsys):
    a = simulate_json(capsys, "--road", "iso8608:B", "--road-seed", "1")
    b = simulate_json(capsys, "--road", "iso8608:B", "--road-seed", "2")
    assert a["rms"] != b["rms"]


@pytest.mark.parametrize("argv,message", [
    (["simulate", "--road", "iso8608:Q"], "--road: road 'iso8608:Q'"),
    (["sweep", "--road", "iso8608:C", "--params", "lambda", "--out", "{tmp}/s"],
     "parameter 'lambda' belongs to the sine road"),
    (["road", "--length", "-1", "--out", "{tmp}/r.csv"], "--length -1"),
    (["road", "--road", "iso8608:A", "--length", "5000", "--out", "{tmp}/r.csv"],
     "the profile ends at"),
])
def test_bad_road_input_is_one_line_exit_2(tmp_path, capsys, argv, message):
    assert cli.main([a.format(tmp=tmp_path) for a in argv]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_a_sweep_on_a_random_road_leaves_out_the_sine_parameters(tmp_path):
    plan = sweep_study(cli.build_parser().parse_args(
        ["sweep", "--road", "iso8608:C", "--out", str(tmp_path / "s")])).plan()
    assert "A" not in plan.params and "lambda" not in plan.params and len(plan.params) == 21
