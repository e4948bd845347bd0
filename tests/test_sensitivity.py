"""SI, fuzzy sets, memberships and agreement against hand-computed values (spec section 7).

The synthetic RMS values are chosen so that the SI of the boundary steps is
exact in floating point: 100*1/1000 == 0.1, 100*6/1000 == 0.6, 100*20/1000 == 2.0.
"""

import math

import pytest

from compare.analysis.agreement import agreement, compare_param, relative_difference
from compare.analysis.sensitivity import (analyze, analyze_table, dominant_set, fuzzy_set,
                                 most_sensitive, step_si)


def test_set_boundaries_are_exact():
    assert fuzzy_set(0.0) == 1
    assert fuzzy_set(0.1) == 1
    assert fuzzy_set(math.nextafter(0.1, 1)) == 2
    assert fuzzy_set(0.6) == 2
    assert fuzzy_set(math.nextafter(0.6, 1)) == 3
    assert fuzzy_set(math.nextafter(2.0, 0)) == 3
    assert fuzzy_set(2.0) == 4
    assert fuzzy_set(math.inf) == 4


# levels 1..14 %; None = a failed run
RMS = [1000, 1001, 1000, 1006, 1000, 1020, None, 100, 102, 100, 101.5, 0, 0, 5]
# step by step, by hand:
SI = [0.1,            # 1000 -> 1001: exactly 0.1, set 1
      100 / 1001,     # 1001 -> 1000: set 1
      0.6,            # 1000 -> 1006: exactly 0.6, set 2
      600 / 1006,     # 1006 -> 1000: 0.596, set 2
      2.0,            # 1000 -> 1020: exactly 2, set 4
      None,           # 1020 -> failed
      None,           # failed -> 100
      2.0,            # 100 -> 102: exactly 2, set 4
      200 / 102,      # 102 -> 100: 1.96, set 3
      1.5,            # 100 -> 101.5: set 3
      100.0,          # 101.5 -> 0: set 4
      0.0,            # 0 -> 0: defined as 0, set 1
      math.inf]       # 0 -> 5: defined as inf, set 4
SETS = [1, 1, 2, 2, 4, None, None, 4, 3, 3, 4, 1, 4]


def test_si_and_membership_by_hand():
    r = analyze(list(range(1, 15)), RMS)
    assert r["si"] == SI
    assert r["sets"] == SETS
    assert r["counts"] == [3, 2, 2, 4]
    assert r["membership"] == [3 / 11, 2 / 11, 2 / 11, 4 / 11]
    assert sum(r["membership"]) == pytest.approx(1)
    assert r["failed"] == 2 and r["failed_runs"] == 1 and r["steps"] == 13
    assert r["si_worst"] == math.inf


def test_si_worst_without_zero_rms():
    r = analyze(list(range(1, 12)), RMS[:11])
    assert r["si_worst"] == 2.0
    assert r["membership"] == [2 / 8, 2 / 8, 2 / 8, 2 / 8]


def test_zero_rms_rules():
    assert step_si(0.0, 0.0) == 0.0
    assert step_si(0.0, 1e-30) == math.inf
    assert step_si(3.0, 0.0) == 100.0


def test_coarse_steps_are_per_one_percent():
    # 10 % steps: a 10 % RMS change is SI 1 per 1 % step
    assert analyze([10, 20, 30], [100, 110, 99])["si"] == [1.0, 1.0]


def test_all_failed_has_no_membership():
    r = analyze([1, 2, 3], [None, 1.0, None])
    assert r["membership"] is None and r["si_worst"] is None and r["failed"] == 2


def test_analyze_table_failed_and_missing_rows():
    rows = [{"model": "analytic", "param": "m", "level_pct": 1, "rms": 1000.0, "status": "ok"},
            {"model": "analytic", "param": "m", "level_pct": 2, "rms": 1001.0, "status": "ok"},
            {"model": "analytic", "param": "m", "level_pct": 3, "rms": None, "status": "failed"}]
    # level 4 is missing: excluded like a failed run
    r = analyze_table(rows, ["analytic"], ["m"], [1, 2, 3, 4])["analytic"]["m"]
    assert r["si"] == [0.1, None, None]
    assert r["membership"] == [1.0, 0.0, 0.0, 0.0] and r["failed"] == 2


def test_dominant_and_most_sensitive():
    assert dominant_set([0, 0, 0.5, 0.5]) == 3  # ties: the lower set
    assert dominant_set(None) is None
    results = {"x": {"membership": [0, 0, 0, 0.2], "si_worst": 3.0},
               "y": {"membership": [0, 0, 0, 0.2], "si_worst": 5.0},
               "z": {"membership": [1, 0, 0, 0], "si_worst": 0.01},
               "w": {"membership": None, "si_worst": None}}
    assert most_sensitive(results) == "y"


def test_agreement_by_hand():
    a = {"p": analyze([1, 2, 3], [100, 102, 100]),   # SI 2 (set 4), 1.96 (set 3)
         "q": analyze([1, 2, 3], [1000, 1001, None])}
    b = {"p": analyze([1, 2, 3], [100, 101, 100]),   # SI 1 (set 3), 0.99 (set 3)
         "q": analyze([1, 2, 3], [1000, 1001, 1000])}
    agr = agreement(a, b, ("a", "b"))
    p = agr["params"]["p"]
    assert p["rms_rel_diff"] == [0.0, 1 / 102, 0.0]
    assert p["si_diff"] == [1.0 - 2.0, 100 / 101 - 200 / 102]
    assert p["same_set"] == [False, True] and p["same_set_fraction"] == 0.5
    assert p["max_membership_diff"] == 0.5  # set 4: 0.5 against 0
    assert p["dominant"] == [3, 3] and p["dominant_agrees"] is True
    q = agr["params"]["q"]
    assert q["same_set"] == [True, None] and q["rms_rel_diff"][2] is None
    assert q["max_membership_diff"] == 0.0
    assert agr["same_set_fraction"] == 2 / 3 and agr["steps_compared"] == 3
    assert agr["worst_param"] == "p"
    assert agr["max_rms_rel_diff"] == 1 / 102


def test_agreement_edge_values():
    assert relative_difference(0.0, 0.0) == 0.0
    assert relative_difference(0.0, 1.0) == math.inf
    assert relative_difference(None, 1.0) is None
    both_inf = compare_param(analyze([1, 2], [0, 1]), analyze([1, 2], [0, 2]))
    assert both_inf["si_diff"] == [0.0] and both_inf["same_set"] == [True]
