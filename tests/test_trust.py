"""Trust every number: a road is its content, files are written whole, sizes are checked,
empty names are refused (the hostile pass of 2026-12; each test reproduces one finding)."""

import subprocess
import sys

import pytest

import compare
from compare import cli, store
from firetruck_core.road import parse_road, read_profile_csv

import helpers

LEVELS = ["--params", "m", "--levels", "90:100:10", "--quiet"]


def run(argv, capsys):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def road_csv(tmp_path):
    path = tmp_path / "A.csv"
    assert cli.main(["road", "--road", "iso8608:C", "--road-seed", "1", "--length", "1000",
                     "--out", str(path)]) == cli.EXIT_OK
    return path


def _scale(path, factor):
    lines = path.read_text().splitlines()
    rows = [line.split(",") for line in lines[1:]]
    path.write_text("\n".join([lines[0]] + [f"{s},{float(z) * factor!r}" for s, z in rows])
                    + "\n")


@pytest.mark.parametrize("command", [["sweep", "--model", "analytic", *LEVELS],
                                     ["gsa", "--method", "morris", "--trajectories", "2",
                                      "--params", "m", "--quiet"]])
def test_a_road_edited_between_sessions_is_refused_naming_the_file(road_csv, tmp_path, capsys,
                                                                   one_line_error, command):
    out = tmp_path / "st"
    argv = [*command, "--road", f"csv:{road_csv}", "--out", str(out)]
    assert cli.main(argv) == cli.EXIT_OK
    table = (out / store.RESULTS).read_text().splitlines()
    (out / store.RESULTS).write_text("\n".join(table[:-1]) + "\n")  # one run to redo
    _scale(road_csv, 4.0)
    code, _, err = run(argv, capsys)
    assert code == cli.EXIT_BAD_INPUT, err
    one_line_error(err)
    assert f"the road file {road_csv.resolve()} has changed" in err
    assert (out / store.RESULTS).read_text().splitlines() == table[:-1]  # nothing mixed in


def test_a_road_edited_during_a_sweep_fails_its_runs_not_silently(road_csv):
    spec = parse_road(f"csv:{road_csv}")
    _scale(road_csv, 2.0)
    with pytest.raises(ValueError, match="has changed since this road was read"):
        spec.road(compare.parameters())


def test_a_truncated_road_csv_is_refused(road_csv):
    text = road_csv.read_text()
    road_csv.write_text(text[: len(text) // 2])  # cut mid-line, as a full disk leaves it
    with pytest.raises(ValueError, match="does not end with a newline"):
        read_profile_csv(road_csv)


def test_one_nan_in_a_road_csv_names_its_line(road_csv):
    lines = road_csv.read_text().splitlines()
    lines[5] = lines[5].split(",")[0] + ",nan"
    road_csv.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"line 6: .*,nan is not finite"):
        read_profile_csv(road_csv)


def test_road_out_on_a_full_disk_keeps_the_previous_profile(road_csv, monkeypatch, capsys,
                                                             one_line_error):
    before = road_csv.read_bytes()
    helpers.disk_fills_after(monkeypatch, 0)
    code, _, err = run(["road", "--road", "iso8608:D", "--length", "500",
                        "--out", str(road_csv)], capsys)
    assert code == cli.EXIT_STORE_WRITE
    one_line_error(err)
    assert road_csv.read_bytes() == before and len(list(road_csv.parent.iterdir())) == 1


@pytest.mark.parametrize("argv, message", [
    (["gsa", "--method", "sobol", "--samples", "0"], "--samples 0: must be a whole number >= 1"),
    (["gsa", "--method", "morris", "--trajectories", "0"],
     "--trajectories 0: must be a whole number >= 1"),
    (["sweep", "--road", ""], "--road is empty"),
    (["sweep", "--out", ""], "--out is empty"),
])
def test_sizes_of_0_and_empty_names_are_refused(tmp_path, capsys, one_line_error, argv,
                                                message):
    argv = argv if "--out" in argv else [*argv, "--out", str(tmp_path / "s")]
    code, _, err = run([*argv, "--quiet"], capsys)
    assert code == cli.EXIT_BAD_INPUT and message in err, err
    one_line_error(err)
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("study", [lambda: compare.Sobol(samples=0),
                                   lambda: compare.Morris(trajectories=None),
                                   lambda: compare.Morris(trajectories=0)])
def test_the_api_refuses_sizes_of_0_and_none(study):
    with pytest.raises(ValueError, match="must be a whole number >= 1"):
        study().plan()


def test_the_api_refuses_an_empty_out(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match="out is empty"):
        compare.OAT(params=["m"], levels=[90, 100]).run("")
    assert list(tmp_path.iterdir()) == []


def test_the_api_takes_a_road_as_its_text():
    r = compare.simulate("analytic", road="iso8608:C")
    assert r.ok and r.solver["road"] == "iso8608:C"


def test_simulate_json_on_a_full_stdout_is_exit_3_in_one_line():
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "compare", "simulate", "--json"],
                              stdout=full, stderr=subprocess.PIPE, text=True, timeout=300)
    assert done.returncode == cli.EXIT_STORE_WRITE
    helpers.one_line_error(done.stderr)
    assert "No space left on device" in done.stderr
