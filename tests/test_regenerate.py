"""`python -m compare regenerate --check` on small temporary stores (a clean one, a dirty
one, a report that differs from its store), the table of committed results, and the
refusal to regenerate from a dirty tree.

Truth: the reports' own writer (compare.reports.oat.write) run on the same store, and the
committed docs/ tree (every result there has a row in the table).
"""

import json
from pathlib import Path

import pytest

from compare import cli
from compare.engine.plan import Plan
from compare.engine.sweep import run_sweep
from compare.reports import oat
from compare.studies import regenerate
from firetruck_core import OutputGrid

ROOT = Path(__file__).resolve().parent.parent
STORE = "docs/small/study"
TABLE = (regenerate.Result("small", "docs/small", (("compare", "sweep", "--out", STORE),),
                           stores=(STORE,)),)


@pytest.fixture(scope="module")
def clean_root(tmp_path_factory):
    """A root with one small OAT store (4 analytic runs, 2 s) and its report."""
    root = tmp_path_factory.mktemp("root")
    plan = Plan(params=("m", "k_rt"), levels=(90, 110), options={"grid": OutputGrid(t_end=2.0)})
    run_sweep(plan, root / STORE)
    oat.write(root / STORE)
    _clean_revisions(root / STORE)
    return root


def _clean_revisions(directory: Path) -> None:
    """The store as if written from a clean checkout (this worktree may be dirty)."""
    for name in ("provenance.json", "report.md", "report.json"):
        path = directory / name
        path.write_text(regenerate.DIRTY.sub(lambda m: m.group(0).removesuffix("+dirty"),
                                             path.read_text()))


@pytest.fixture
def root(clean_root, tmp_path):
    import shutil
    copy = tmp_path / "root"
    shutil.copytree(clean_root, copy)
    return copy


def test_a_clean_store_and_its_report_pass(root):
    # the report was built by its store's own writer, so what its store gives today is it
    (root / STORE / "report.md").write_text(
        oat.markdown(_built(root)))  # written with the relative path, as the commands do
    assert regenerate.check(root=root, results=TABLE) == []


def _built(root):
    import os
    before = os.getcwd()
    os.chdir(root)
    try:
        return oat.build(STORE)
    finally:
        os.chdir(before)


def test_a_dirty_revision_is_named(root):
    (root / STORE / "report.md").write_text(oat.markdown(_built(root)))
    provenance = root / STORE / "provenance.json"
    data = json.loads(provenance.read_text())
    data["sessions"][0]["git_revision"] = "0123456789abcdef0123456789abcdef01234567+dirty"
    provenance.write_text(json.dumps(data, indent=1))
    problems = regenerate.check(root=root, results=TABLE)
    assert problems == ["small: docs/small/study/provenance.json names the dirty revision "
                        "0123456789abcdef0123456789abcdef01234567+dirty"]


def test_a_report_that_is_not_its_stores_is_named(root):
    (root / STORE / "report.md").write_text(oat.markdown(_built(root)) + "an edit\n")
    report = root / STORE / "report.json"
    data = json.loads(report.read_text())
    data["runs"] = {"analytic": {"ok": 99}}  # not what the store holds
    report.write_text(json.dumps(data))
    assert regenerate.check(root=root, results=TABLE) == [
        "small: docs/small/study/report.md is not what its store gives today",
        "small: docs/small/study/report.json is not what its store gives today"]


def test_round_off_in_a_report_json_is_not_a_difference():
    assert regenerate.same_json({"delta": 0.07575453208131327}, {"delta": 0.07575453208131334})
    assert not regenerate.same_json({"delta": 0.0757}, {"delta": 0.0758})


def test_check_from_the_command_line_exits_1_and_says_which(root, monkeypatch, capsys):
    monkeypatch.setattr(regenerate, "RESULTS", TABLE)
    monkeypatch.setattr(regenerate, "ROOT", root)
    (root / STORE / "report.md").write_text("not the report\n")
    assert cli.main(["regenerate", "--check"]) == cli.EXIT_FAILED
    out, err = capsys.readouterr()
    assert out == "small: docs/small/study/report.md is not what its store gives today\n"
    assert err == "regenerate --check: 1 result(s), 1 problem(s)\n"
    assert cli.main(["regenerate", "--check", "--only", "other"]) == cli.EXIT_BAD_INPUT


def test_every_committed_result_is_in_the_table():
    """Every store and page under docs/ that a command writes has its row (so --check and
    the rebuild miss none), and every row's result is committed."""
    covered = [ROOT / path for r in regenerate.RESULTS for path in (r.path, *r.also)]
    stores = [p.parent for p in (ROOT / "docs").rglob("provenance.json")]
    pages = [ROOT / "docs" / n for n in ("teaching.md", "truck.gif", "teaching.ipynb")]
    for path in stores + pages + list((ROOT / "docs" / "modes").glob("*.json")):
        assert any(path == c or c in path.parents for c in covered), path
    assert all(p.exists() for p in covered)


def test_regenerate_refuses_a_dirty_tree(monkeypatch):
    monkeypatch.setattr(regenerate, "git_revision", lambda: "0123456+dirty")
    with pytest.raises(RuntimeError, match="needs a clean checkout"):
        regenerate.regenerate("ride")
