"""Reproduction of the paper: distance to Table 2, findings checks, calibration scoring, CLI."""

import json

import pytest

from firetruck_core import NAMES, nominal
from compare.analysis import paper_checks
from compare.studies.calibrate import Point, T_STARTS, sampled_levels, score
from compare.cli import main
from compare.analysis.paper import TABLE2
from compare.analysis.sensitivity import analyze


def test_distance_is_zero_for_the_paper_and_hand_computed_otherwise():
    assert paper_checks.membership_distance({p: m for p, (_, m) in TABLE2.items()}) == 0
    # m's paper row is [0, 0.85, 0.05, 0.1]: against [1, 0, 0, 0] the mean |diff| is 2/4
    assert paper_checks.membership_distance({"m": [1, 0, 0, 0]}) == pytest.approx(0.5)
    assert paper_checks.membership_distance({"m": None, "b": [0, 1, 0, 0]}) == 0
    assert paper_checks.membership_distance({}) is None


def test_trivial_baselines():
    base = paper_checks.trivial_baselines()
    values = sorted(base.values())
    # every parameter [1,0,0,0]: sum over Table 2 of (1 - m1) + m2 + m3 + m4 = 2 (1 - m1)
    not_sensitive = sum(2 * (1 - m[0]) for _, m in TABLE2.values()) / (4 * 23)
    assert not_sensitive in [pytest.approx(v) for v in values]
    assert 0.1 < values[0] < values[1] < 0.25


def synthetic(levels, rms):
    return analyze(levels, rms)


def test_findings_on_a_synthetic_study():
    levels = list(range(1, 201))
    flat = [1.0] * 200
    # v: SI in all four sets; everything else flat (not sensitive at all)
    v_rms = [1.0]
    for i in range(199):
        step = (0.05, 0.3, 1.0, 5.0)[i % 4] / 100
        v_rms.append(v_rms[-1] * (1 + step))
    results = {p: synthetic(levels, flat) for p in NAMES}
    results["v"] = synthetic(levels, v_rms)
    # s_rs: extremely sensitive everywhere
    results["s_rs"] = synthetic(levels, [1.0 * 1.05 ** i for i in range(200)])
    findings = {f["finding"]: f for f in paper_checks.check_findings(results, nominal())}
    assert findings["s_rs is the most sensitive parameter (largest set-4 membership, 0.7)"][
        "agrees"]
    assert findings["v is the only parameter with membership in all four sets"]["agrees"]
    assert all(findings[f"{p} is not sensitive at all (set 1 membership 1)"]["agrees"]
               for p in paper_checks.NOT_SENSITIVE)
    # the v pattern puts a quarter of any range into set 4: the 66-77 km/h claim fails
    assert not findings["v extremely sensitive in 66-77 km/h"]["agrees"]


def test_named_range_counts_only_steps_inside_the_range():
    levels = list(range(1, 201))
    # m0 = 7200 kg: 1500 kg is 20.8 % of it, so levels 1..20 lie below it: 19 steps inside
    rms = [1.0]
    for i in range(1, 200):
        rms.append(rms[-1] * (1.05 if i < 20 else 1.0))
    results = {"m": analyze(levels, rms)}
    finding = [f for f in paper_checks.check_findings(results, nominal())
               if f["finding"].startswith("m extremely")][0]
    assert finding["agrees"] and "100 % of the 19 steps" in finding["ours"]


def test_calibration_score_by_hand():
    pairs, levels = sampled_levels(100)  # pairs (1, 2) and (101, 102), plus 100 %
    assert pairs == [(1, 2), (101, 102)] and levels == [1, 2, 100, 101, 102]
    rms = {}
    for p in NAMES:
        for lvl in levels:
            rms[f"{p}:{lvl}"] = [1.0, 1.0, 1.0]
    # k_rs: +3 % over the first pair (set 4) with the whole record; +0.5 % (set 2) after 5 s
    rms["k_rs:2"] = [1.03, 1.005, 1.0]
    rms["k_rs:100"] = [2.0, 2.0, 2.0]  # nominal RMS 2: relative to it the step is 1.5 %
    rms["s_fs:101"] = None  # a failed run: its pair is excluded
    data = {"pairs_every": 100, "rms": rms}
    whole = score(data, T_STARTS.index(0.0), "previous")
    assert whole["memberships"]["k_rs"] == [0.5, 0, 0, 0.5]
    assert whole["memberships"]["s_fs"] == [1, 0, 0, 0] and whole["failed_steps"] == 1
    late = score(data, T_STARTS.index(5.0), "previous")
    assert late["memberships"]["k_rs"] == [0.5, 0.5, 0, 0]
    to_nominal = score(data, 0, "nominal")
    assert to_nominal["memberships"]["k_rs"] == [0.5, 0, 0.5, 0]
    assert Point(0.02, 20.0, 50.0).key == "A0.02_lambda20_v50_nogravity_as-written"


def test_reproduce_cli_end_to_end(tmp_path):
    out = tmp_path / "repro"
    code = main(["reproduce", "--model", "analytic", "--params", "m,A", "--levels", "1:200:40",
                 "--quiet", "--out", str(out)])
    assert code == 0
    text = (out / "reproduction.md").read_text()
    assert "## Distance to Table 2" in text and "## Physics or numerics?" in text
    assert "Regenerate: `python -m compare reproduce" in text
    data = json.loads((out / "reproduction.json").read_text())
    report = json.loads((out / "study" / "report.json").read_text())
    memberships = {p: r["membership"] for p, r in report["models"]["analytic"].items()}
    assert data["distance"]["analytic"] == pytest.approx(
        paper_checks.membership_distance(memberships))
    assert (out / "study" / "rms.png").exists()
    # the baselines and the findings are over the parameters run (m and A), not all 23
    assert data["params"] == ["m", "A"]
    assert data["baselines"] == paper_checks.trivial_baselines(["m", "A"])
    assert data["baselines"] != paper_checks.trivial_baselines()
    assert "over the 2 parameters run" in text and "Parameters run: 2 of the paper's 23" in text
    findings = [f["finding"] for f in data["findings"]["analytic"]]
    assert findings and all(f.startswith(("m ", "A ")) for f in findings), findings
    assert "n/a" not in text


def test_a_study_of_some_parameters_is_checked_over_those():
    """`reproduce --params m,k_rs,v`: the distance and its baselines over the same three
    parameters (by hand: Table 2's rows of m, k_rs, v against [1, 0, 0, 0]), and only the
    findings about them, their comparisons among the three."""
    levels = list(range(1, 201))
    results = {p: analyze(levels, [1.0 * 1.001 ** i for i in range(200)])
               for p in ("m", "k_rs", "v")}
    baselines = paper_checks.trivial_baselines(["m", "k_rs", "v"])
    by_hand = sum(2 * (1 - TABLE2[p][1][0]) for p in ("m", "k_rs", "v")) / 12
    assert baselines["every parameter 'not sensitive' [1, 0, 0, 0]"] == pytest.approx(by_hand)
    findings = paper_checks.check_findings(results, nominal())
    texts = [f["finding"] for f in findings]
    assert not any("s_rs" in t for t in texts)  # s_rs was not run
    assert "v is the only parameter with membership in all four sets (among the 3 " \
           "parameters run)" in texts
    assert all("n/a" not in f["ours"] for f in findings)
    assert sorted({t.split()[0] for t in texts}) == ["k_rs", "m", "v"]


def test_the_reproduction_page_is_built_of_short_functions():
    import ast
    import inspect

    from compare.studies import reproduce

    tree = ast.parse(inspect.getsource(reproduce))
    lengths = {n.name: n.end_lineno - n.lineno + 1 for n in ast.walk(tree)
               if isinstance(n, ast.FunctionDef)}
    assert max(lengths.values()) <= 60, lengths


def test_calibrate_cli_rejects_bad_input(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["calibrate", "--out", str(out), "--v", "0"]) == 2
    assert "--v" in capsys.readouterr().err
    assert main(["calibrate", "--out", str(out), "--gravity", "maybe"]) == 2
    assert "--gravity" in capsys.readouterr().err
    assert not out.exists()  # refused before anything is written


def test_jumps_pick_the_step_that_stands_out_from_its_neighbours():
    from compare.studies.reproduce import jumps
    levels = list(range(1, 31))
    rms = [1.0 * 1.01 ** i for i in range(30)]  # SI about 1 everywhere (set 3)
    rms[15:] = [x * 1.2 for x in rms[15:]]  # one step of about 21 %
    results = {"k_rs": analyze(levels, rms), "m": analyze(levels, [1.0] * 30)}
    (param, i, j, si), = jumps(results, top=1)
    assert (param, i, j) == ("k_rs", 15, 16) and si == pytest.approx(100 * (1.01 * 1.2 - 1))
