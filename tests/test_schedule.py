"""The sweep's cost model and scheduling (compare.engine.schedule) and --jobs' default.

Truths: the models' own path choice (STIFF_BELOW), the store written by one process (the
workers must give the same rows), and arithmetic of a known run history (the time left).
"""

import csv
import json

import pytest

import importlib

from compare.cli import main
from compare.engine import executors, schedule
from compare.engine.plan import Plan
from compare.engine.sweep import tasks
from firetruck_core import nominal


def test_stiff_below_is_the_models_own_path_choice():
    """The cost model's stiff band is where each model switches to its stiff path."""
    own = {m: importlib.import_module(f"{m}_model.simulate").STIFF_BELOW
           for m in ("analytic", "mbs")}  # the modules (the packages export a function)
    assert schedule.STIFF_BELOW == own


def test_run_cost_by_path_and_law():
    point = nominal().to_dict()
    assert schedule.run_cost("mbs", point) == schedule.EXPLICIT_S["mbs"]
    s0, s1 = schedule.STIFF_S["mbs"]["d_rs"]
    assert schedule.run_cost("mbs", {**point, "d_rs": 0.3}) == pytest.approx(s0 + 0.3 * s1)
    # the smaller exponent costs more (the line's slope), on the law that has it
    assert schedule.run_cost("mbs", {**point, "d_rs": 0.1}) > \
        schedule.run_cost("mbs", {**point, "d_rs": 0.5})
    # 0.55 is stiff for the MBS (below 0.6), just above the stiff band for the analytic model
    s0, s1 = schedule.STIFF_S["mbs"]["s_ft"]
    assert schedule.run_cost("mbs", {**point, "s_ft": 0.55}) == pytest.approx(s0 + 0.55 * s1)
    s0, s1 = schedule.NEAR_S["analytic"]
    assert schedule.run_cost("analytic", {**point, "s_ft": 0.55}) == pytest.approx(
        max(schedule.EXPLICIT_S["analytic"], s0 + 0.55 * s1))
    assert schedule.run_cost("analytic", {**point, "s_ft": 0.85}) == \
        schedule.EXPLICIT_S["analytic"]
    assert schedule.run_cost("my_module:model", point) == schedule.UNIT_S


def test_longest_first_puts_the_stiff_runs_first_and_keeps_ties_in_order():
    plan = Plan(models=("mbs",), params=("k_fs", "s_rs"), levels=(10, 30, 100))
    ordered = schedule.longest_first(tasks(plan))
    assert [(t.param, t.level_pct) for t in ordered] == [
        ("s_rs", 10), ("s_rs", 30), ("k_fs", 10), ("k_fs", 30), ("k_fs", 100), ("s_rs", 100)]


def test_time_left_is_the_cost_left_at_the_measured_rate():
    """A stiff and an explicit MBS run on two workers: after the stiff one, whose run took
    6 s, the time left is 6 s x cost left / cost done, shared by the two."""
    point = nominal().to_dict()

    class Task:
        def __init__(self, p):
            self.model = type("M", (), {"name": "mbs"})()
            self.sample = type("S", (), {"point": p})()

    stiff, explicit = Task({**point, "d_rs": 0.3}), Task(point)
    progress = schedule.Progress([stiff, explicit], workers=2)
    # before a run has ended: the cost model's seconds, shared by the two workers
    assert progress.left_s() == pytest.approx((schedule.task_cost(stiff)
                                               + schedule.task_cost(explicit)) / 2)
    progress.finished(stiff, 6.0)
    assert progress.left_s() == pytest.approx(
        6.0 * schedule.task_cost(explicit) / schedule.task_cost(stiff) / 2)


def test_default_jobs_is_the_affinity(monkeypatch):
    monkeypatch.setattr(schedule.os, "sched_getaffinity", lambda pid: {0, 3, 5})
    assert schedule.default_jobs() == 3
    assert schedule.jobs_for(600.0) == 3
    assert schedule.jobs_for(0.5) == 1  # a pool would not pay for its start-up
    assert schedule.jobs_for(600.0, 1) == 1


def test_jobs_not_given_is_auto_and_one_stays_inline():
    assert isinstance(executors.executor_factory(None), executors.AutoJobs)
    assert executors.executor_factory(1) is executors.InlineExecutor
    assert executors.AutoJobs().for_cost(0.1) is executors.InlineExecutor


def _rows(directory):
    with open(directory / "results.csv", newline="") as fh:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(fh)]


def test_jobs_1_and_2_and_the_default_give_the_same_store(tmp_path, monkeypatch):
    """The same sweep in this process, in two workers and with --jobs not given (two
    processors, a plan costly enough for a pool): the same rows bit for bit, the run walls
    aside; the default ran in worker processes."""
    monkeypatch.setattr(schedule, "default_jobs", lambda: 2)
    argv = ["sweep", "--model", "analytic", "--params", "s_rs,k_ft", "--levels", "30:60:30",
            "--quiet"]
    stores = {}
    for label, jobs in (("one", ["--jobs", "1"]), ("two", ["--jobs", "2"]), ("default", [])):
        stores[label] = tmp_path / label
        assert main([*argv, *jobs, "--out", str(stores[label])]) == 0
    assert _rows(stores["one"]) == _rows(stores["two"]) == _rows(stores["default"])
    # the s_rs levels below 0.5 took the stiff path: the plan costs more than a pool's start-up
    executor = [json.loads((stores[k] / "provenance.json").read_text())["sessions"][-1]
                ["executor"] for k in ("one", "two", "default")]
    assert executor == ["InlineExecutor", "ProcessPoolExecutor", "ProcessPoolExecutor"]
