"""`verify`'s evidence and the options that make any model's ladder like a truck's: the
per-point table (`--json` points, `--csv`), the figures (`--plots`), `--tol`, `--set`,
`--fix`, `--bounds`, `--output`.

Truths: the hostile_models' closed forms (f = a + 2 b, g = a b) and what each option
promises (a held value at every point, a range in percent of nominal).
"""

import csv
import json

import pytest

from compare import cli

PAIR = "hostile_models:reference,hostile_models:two_outputs"


def verify_json(args, capsys):
    code = cli.main(["verify", *args, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_points_table_holds_every_point_output_and_difference(tmp_path, capsys):
    path = tmp_path / "points.csv"
    code, record = verify_json(["--model", "hostile_models:reference,hostile_models:tiny",
                                "--points", "4", "--csv", str(path)], capsys)
    rows = record["points"]
    assert [r["point"] for r in rows] == [0, 1, 2, 3, 4]
    for r in rows:
        assert r["output:hostile_models:reference"] == pytest.approx(r["a"] + 2 * r["b"])
        assert r["output:hostile_models:tiny"] == 5e-5
        assert r["difference:hostile_models:tiny"] == pytest.approx(
            abs(5e-5 - (r["a"] + 2 * r["b"])) / (r["a"] + 2 * r["b"]))
        assert r["basis:hostile_models:tiny"] == "relative"
        assert r["threshold:hostile_models:tiny"] == 1e-4
    with open(path, newline="") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 5 and float(table[3]["a"]) == rows[3]["a"]


def test_plots_are_written_readable(tmp_path, capsys):
    from PIL import Image

    code = cli.main(["verify", "--model", "hostile_models:reference,hostile_models:nan_series",
                     "--points", "2", "--plots", str(tmp_path / "plots")])
    assert code == 1 and (tmp_path / "plots" / "points.png").is_file()
    code = cli.main(["verify", "--model", "quarter_car.ode:model,quarter_car.mbs:model",
                     "--points", "1", "--plots", str(tmp_path / "qc")])
    assert code == 0
    for name in ("points.png", "worst_series.png"):
        image = Image.open(tmp_path / "qc" / name)
        width, height = image.size
        assert image.info["dpi"][0] >= 149 and height >= width / 3, (name, image.info)


def test_set_fix_and_bounds_shape_the_sample(capsys):
    code, record = verify_json(["--model", PAIR.split(",")[0], "--points", "20", "--set",
                                "a=3", "--bounds", "b=90:110"], capsys)
    rows = record["points"]
    assert all(r["a"] == 3.0 for r in rows)
    assert all(1.8 <= r["b"] <= 2.2 for r in rows) and len({r["b"] for r in rows}) == 21
    code, record = verify_json(["--model", PAIR.split(",")[0], "--points", "5", "--fix", "b"],
                               capsys)
    assert all(r["b"] == 2.0 for r in record["points"])
    assert cli.main(["verify", "--model", PAIR.split(",")[0], "--fix", "zz"]) == 2
    assert "zz" in capsys.readouterr().err


def test_output_picks_a_declared_output(capsys):
    pair = "hostile_models:two_outputs,hostile_models:two_outputs_g_off"
    code, record = verify_json(["--model", pair, "--points", "2", "--output", "f"], capsys)
    assert code == 0 and record["output"] == "f"
    code, record = verify_json(["--model", pair, "--points", "2", "--output", "g"], capsys)
    agreement = next(r for r in record["rungs"] if r["name"] == "agreement")
    assert code == 1 and agreement["measured"] == pytest.approx(0.01, rel=1e-6)
    assert cli.main(["verify", "--model", pair, "--output", "h"]) == 2
    assert "declares no output 'h'" in capsys.readouterr().err


def test_tolerances_are_set_shown_and_checked(capsys):
    code, record = verify_json(["--model", "hostile_models:reference,hostile_models:tiny",
                                "--points", "0", "--tol", "agreement=2"], capsys)
    assert code == 0 and record["tolerances"]["agreement"] == 2.0
    assert cli.main(["verify", "--model", "hostile_models:reference", "--tol",
                     "agreemnt=1"]) == 2
    assert "unknown rung 'agreemnt'" in capsys.readouterr().err
    assert cli.main(["verify", "--model", "hostile_models:reference", "--tol",
                     "order=-1"]) == 2
    cli.main(["verify", "--model", "hostile_models:reference", "--points", "0"])
    assert "tolerances: agreement 0.0001" in capsys.readouterr().out


def test_reference_rung_joins_the_trucks_rungs(tmp_path, capsys, monkeypatch):
    """`verify --model analytic --reference F` adds the reference rung to the trucks' own."""
    from compare.engine import truck_rungs
    from compare.engine.rungs import Rung

    monkeypatch.setattr(truck_rungs, "run_ladder", lambda model, params: [
        Rung("linear limit", 0.0, 1.0, True, "stub of the trucks' rungs")])
    path = tmp_path / "ref.csv"
    path.write_text("v,expected,tolerance\n40,0.3,1\n")
    code, record = verify_json(["--model", "analytic", "--reference", str(path)], capsys)
    assert [r["name"] for r in record["rungs"]] == ["linear limit", "reference"]
    assert code == 0
