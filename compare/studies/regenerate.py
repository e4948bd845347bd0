"""Every result committed under docs/, rebuilt by the commands that made it, or checked.

    python -m compare regenerate [--only NAME] [--check]

`RESULTS` is the one table of the committed results: each one's name, where it lives and
the commands that make it (read off each result's provenance and its docs page), in the
order they depend on each other (the calibration page goes into the gravity reproduction,
the OAT study's ranking into the global reports).

Regenerating needs a clean code tree (`provenance.git_revision` without "+dirty": changes
under docs/ are results, not code) so that every result it writes names a clean revision;
a result's old stores are removed first (a sweep would resume them, not rebuild them).

`--check` runs no model: every committed store report (report.md, report.json) is rebuilt
from its store in memory and compared with the committed text; so are the reproduction's
store-made parts (reproduction.json, reproduction.md but its physics-or-numerics section,
which reruns models) and the calibration page (from its cached points). Every committed
file is searched for a "+dirty" revision, and every store for `ok` rows whose error
estimate is above the accuracy its model was asked for (today such a run is `uncertain`).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from compare import store
from compare.engine.provenance import git_revision
from compare.reports import gsa as gsa_report
from compare.reports import oat as oat_report
from compare.studies import calibrate, reproduce

ROOT = Path(__file__).resolve().parents[2]
DOCS = "docs"
CALIBRATION_STEPS = 100_000  # the committed points' --max-steps (their records say so)


@dataclass(frozen=True)
class Result:
    """One committed result: `name` (for --only), `path` (from the repository root), the
    `commands` that make it (`python -m ARGS...`; in order), the stores it holds (removed
    before a rebuild), where a command's standard output goes (`stdout`), and the other
    files its commands write (`also`)."""

    name: str
    path: str
    commands: tuple[tuple[str, ...], ...]
    stores: tuple[str, ...] = ()
    stdout: str | None = None
    also: tuple[str, ...] = ()


def _c(*args: str) -> tuple[str, ...]:
    return ("compare", *args)


_GLOBAL = "docs/global-sensitivity"
_RIGHT = ("--seed", "0", "--jobs", "2", "--quiet")
RESULTS = (
    Result("calibration", "docs/calibration", (
        _c("calibrate", "--out", "docs/calibration", "--lambda", "7.5,10,15,20,25,30,40",
           "--v", "40,50,60", "--quiet"),
        _c("calibrate", "--out", "docs/calibration", "--A", "0.01,0.04", "--lambda", "20,30",
           "--v", "50", "--quiet"),
        _c("calibrate", "--out", "docs/calibration", "--lambda", "20,30", "--v", "50",
           "--rear-road", "zero-before-delay", "--quiet"),
        _c("calibrate", "--out", "docs/calibration", "--gravity", "on",
           "--lambda", "15,17.5,20,25,30,40", "--v", "50", "--quiet"),
        _c("calibrate", "--out", "docs/calibration", "--gravity", "on", "--lambda", "20",
           "--v", "40", "--quiet"),
        _c("calibrate", "--out", "docs/calibration", "--gravity", "on", "--lambda", "20,40",
           "--v", "60", "--quiet")), stores=("docs/calibration",)),
    Result("reproduction", "docs/reproduction", (
        _c("reproduce", "--out", "docs/reproduction", "--jobs", "2", "--quiet"),),
        stores=("docs/reproduction/study",)),
    Result("reproduction-gravity", "docs/reproduction-gravity", (
        _c("reproduce", "--model", "analytic", "--gravity", "--out",
           "docs/reproduction-gravity", "--calibration", "docs/calibration", "--quiet"),),
        stores=("docs/reproduction-gravity/study",)),
    Result("morris-analytic", f"{_GLOBAL}/morris-analytic", (
        _c("gsa", "--method", "morris", "--model", "analytic", "--trajectories", "20",
           *_RIGHT, "--out", f"{_GLOBAL}/morris-analytic"),
        _c("report", f"{_GLOBAL}/morris-analytic", "--oat", "docs/reproduction/study")),
        stores=(f"{_GLOBAL}/morris-analytic",)),
    Result("sobol-analytic-top6", f"{_GLOBAL}/sobol-analytic-top6", (
        _c("gsa", "--method", "sobol", "--model", "analytic", "--params",
           "lambda,s_rs,a,A,v,s_ft", "--samples", "128", *_RIGHT,
           "--out", f"{_GLOBAL}/sobol-analytic-top6"),
        _c("report", f"{_GLOBAL}/sobol-analytic-top6", "--oat", "docs/reproduction/study")),
        stores=(f"{_GLOBAL}/sobol-analytic-top6",)),
    Result("delta-analytic", f"{_GLOBAL}/delta-analytic", (
        _c("gsa", "--method", "delta", "--model", "analytic", "--samples", "1000", *_RIGHT,
           "--out", f"{_GLOBAL}/delta-analytic"),
        _c("report", f"{_GLOBAL}/delta-analytic", "--oat", "docs/reproduction/study")),
        stores=(f"{_GLOBAL}/delta-analytic",)),
    Result("pawn-analytic", f"{_GLOBAL}/pawn-analytic", (
        _c("gsa", "--method", "pawn", "--model", "analytic", "--samples", "1000", *_RIGHT,
           "--out", f"{_GLOBAL}/pawn-analytic"),
        _c("report", f"{_GLOBAL}/pawn-analytic", "--oat", "docs/reproduction/study")),
        stores=(f"{_GLOBAL}/pawn-analytic",)),
    Result("ride", "docs/ride", (_c("ride", "--out", "docs/ride", "--quiet"),),
           stores=("docs/ride/oat-sine", "docs/ride/oat-iso8608-C", "docs/ride/comfort")),
    Result("modes-gravity", "docs/modes/gravity.json",
           (_c("modes", "--model", "both", "--gravity", "--json"),),
           stdout="docs/modes/gravity.json"),
    Result("modes-linear-limit", "docs/modes/linear-limit.json",
           (_c("modes", "--model", "both", *[a for n in ("s_fs", "s_rs", "s_ft", "s_rt", "d_fs",
                                                         "d_rs") for a in ("--set", f"{n}=1")],
               "--json"),), stdout="docs/modes/linear-limit.json"),
    # teaching.md, its figures and measurements.json, mbs-step-by-step.md (from the notebook's
    # outputs); then the notebook, which quotes measurements.json, is run on them
    Result("teaching", "docs/teaching.md", (("compare.studies.teaching", "docs/"),),
           also=("docs/teaching", "docs/modes/equivalent-linear.json", "docs/tutorial.ipynb",
                 "docs/teaching-plan.md", "docs/mbs-step-by-step.md")),
    Result("animation", "docs/truck.gif", (_c("animate", "--out", "docs/truck.gif"),)),
    Result("notebook", "docs/teaching.ipynb", (
        ("jupyter", "execute", "--inplace", "docs/teaching.ipynb"),)),
)
NAMES = tuple(r.name for r in RESULTS)


def command_line(args: tuple[str, ...]) -> str:
    """The shell line of one command.

    Example
    -------
    >>> command_line(("compare", "ride", "--out", "docs/ride", "--quiet"))
    'python -m compare ride --out docs/ride --quiet'
    """
    return " ".join(("python", "-m", *args))


def selected(only: str | None, results: tuple[Result, ...] | None = None
             ) -> tuple[Result, ...]:
    """The results (of `results`, default RESULTS) to regenerate or check: all, or the one
    named (ValueError otherwise)."""
    results = RESULTS if results is None else results
    if only is None:
        return results
    names = [r.name for r in results]
    if only not in names:
        raise ValueError(f"--only {only!r}: not a committed result; one of {', '.join(names)}")
    return tuple(r for r in results if r.name == only)


def regenerate(only: str | None = None, root: Path = ROOT, echo=print) -> None:
    """Rebuild the results by their commands, from a clean code tree.

    Parameters
    ----------
    only : str or None
        One result's name (`NAMES`), or None for all of them in order.
    root : Path
        The repository root the commands run in.
    echo : callable
        Where each command is said before it runs.

    Raises
    ------
    RuntimeError
        The code tree is not clean, or a command failed (its exit code).
    """
    revision = git_revision()
    if revision is None or revision.endswith("+dirty"):
        raise RuntimeError(f"regenerate needs a clean checkout (git revision {revision}): "
                           "commit or stash the code first, so that every result names it")
    for result in selected(only):
        for directory in result.stores:
            shutil.rmtree(root / directory, ignore_errors=True)
        for args in result.commands:
            echo(command_line(args) + (f" > {result.stdout}" if result.stdout else ""))
            done = subprocess.run([sys.executable, "-m", *args], cwd=root,
                                  stdout=subprocess.PIPE if result.stdout else None, text=True)
            if done.returncode != 0:
                raise RuntimeError(f"{result.name}: {command_line(args)} exited with "
                                   f"{done.returncode}")
            if result.stdout:
                (root / result.stdout).write_text(done.stdout)


# -- the check ---------------------------------------------------------------------------

DIRTY = re.compile(r"\b[0-9a-f]{7,40}\+dirty\b")
STATUS_SLACK = 1e-9  # an estimate at the accuracy passes (the check's own atol)
# JSON numbers of a report compare to this relative tolerance: the estimators' sums change
# in their last digits with the BLAS and its threads (delta at 1e-16, measured).
JSON_RTOL = 1e-9


def check(only: str | None = None, root: Path | None = None,
          results: tuple[Result, ...] | None = None) -> list[str]:
    """What is wrong with the committed results, without running a model: one line each
    (an empty list: all is well). See the module doc for what is checked.

    Parameters
    ----------
    only : str or None
        One result's name, or None for all.
    root : Path or None
        The repository root (default ROOT; a copy of it, in tests).
    results : tuple of Result or None
        The table (default RESULTS).

    Returns
    -------
    list of str
    """
    root, results = ROOT if root is None else root, RESULTS if results is None else results
    problems = []
    for result in selected(only, results):
        path = root / result.path
        if not path.exists():
            problems.append(f"{result.name}: {result.path} is missing")
            continue
        problems += [f"{result.name}: {p}" for p in dirty_revisions(path, root)]
        for directory in _stores_under(path):
            problems += [f"{result.name}: {p}" for p in _check_store(directory, root, results)]
        if result.name.startswith("reproduction"):
            problems += [f"{result.name}: {p}" for p in _check_reproduction(path, root)]
        if result.name == "calibration":
            problems += [f"{result.name}: {p}" for p in _check_calibration(path, root)]
    return problems


def dirty_revisions(path: Path, root: Path) -> list[str]:
    """Every file under `path` (or `path`) that names a "+dirty" revision, with the first."""
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    found = []
    for f in files:
        if f.suffix not in (".json", ".md", ".csv", ".ipynb"):
            continue
        hit = DIRTY.search(f.read_text(encoding="utf-8", errors="replace"))
        if hit:
            found.append(f"{f.relative_to(root)} names the dirty revision {hit.group(0)}")
    return found


def _stores_under(path: Path) -> list[Path]:
    if not path.is_dir():
        return []
    return sorted(p.parent for p in path.rglob(store.PROVENANCE)
                  if (p.parent / "results.csv").exists())


def _check_store(directory: Path, root: Path, results: tuple[Result, ...]) -> list[str]:
    """A store's committed report against the one its rows give today; today's statuses."""
    name = directory.relative_to(root)
    problems = []
    provenance = store.read_provenance(directory)
    rows = store.read_rows(directory, provenance)
    # The MBS's check passes only where its estimate is within the accuracy (both paths);
    # the analytic model's explicit estimate is not judged (its AccuracyCheck has no verdict),
    # and a row does not say which path it took.
    asked = {m: s.get("accuracy") for m, s in provenance.get("settings", {}).items()
             if isinstance(s, dict) and m == "mbs"}
    stale = [r for r in rows if r["status"] == "ok" and r.get("error_estimate") is not None
             and asked.get(r["model"]) is not None
             and r["error_estimate"] > asked[r["model"]] * (1 + STATUS_SLACK)]
    if stale:
        problems.append(f"{name}: {len(stale)} row(s) ok with an error estimate above the "
                        "accuracy asked for (today: uncertain), e.g. "
                        + _describe(stale[0], asked))
    if (directory / oat_report.REPORT_MD).exists():
        problems += [f"{name}/{file} is not what its store gives today"
                     for file in _stale_report(directory, root, results)]
    return problems


def _describe(row: dict, asked: dict) -> str:
    where = " ".join(f"{k} {row[k]}" for k in ("param", "level_pct") if k in row)
    return (f"{row['model']} {where}: estimate {row['error_estimate']:.2g} > "
            f"{asked[row['model']]:g}")


def _stale_report(directory: Path, root: Path, results: tuple[Result, ...]) -> list[str]:
    """The report files of the store that differ from today's build of them."""
    relative = directory.relative_to(root)
    provenance = store.read_provenance(directory)
    with _cwd(root):  # the reports name their stores as the commands gave them
        if store.is_global(provenance):
            oat = _oat_of(relative, results)
            rep = gsa_report.build(relative, oat)
            md, js = gsa_report.markdown(rep), gsa_report.to_json(rep)
        else:
            rep = oat_report.build(relative)
            md, js = oat_report.markdown(rep), oat_report.to_json(rep)
    stale = []
    if (directory / oat_report.REPORT_MD).read_text(encoding="utf-8") != md:
        stale.append(oat_report.REPORT_MD)
    committed = json.loads((directory / oat_report.REPORT_JSON).read_text(encoding="utf-8"))
    if not same_json(committed, json.loads(json.dumps(js, allow_nan=False))):
        stale.append(oat_report.REPORT_JSON)
    return stale


def same_json(a, b, rtol: float = JSON_RTOL) -> bool:
    """Two JSON values equal, their numbers to `rtol` (relative).

    Example
    -------
    >>> same_json({"x": [1.0, "a"]}, {"x": [1.0 + 1e-15, "a"]}), same_json([1], [2])
    (True, False)
    """
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_json(a[k], b[k], rtol) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same_json(x, y, rtol) for x, y in zip(a, b))
    numbers = (int, float)
    if isinstance(a, numbers) and isinstance(b, numbers) and not isinstance(a, bool) \
            and not isinstance(b, bool):
        return a == b or abs(a - b) <= rtol * max(abs(a), abs(b))
    return a == b


def _oat_of(relative: Path, results: tuple[Result, ...]) -> str | None:
    """The OAT store a committed global report set beside its ranking (its command's --oat)."""
    for result in results:
        for args in result.commands:
            if args[1:3] == ("report", str(relative)) and "--oat" in args:
                return args[args.index("--oat") + 1]
    return None


@contextlib.contextmanager
def _cwd(path: Path):
    before = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(before)


def _check_reproduction(path: Path, root: Path) -> list[str]:
    """reproduction.json, and reproduction.md but its physics-or-numerics section (which
    reruns models), against what the study's store gives today."""
    with _cwd(root):
        rep = oat_report.build(path.relative_to(root) / reproduce.STUDY_DIR)
    base = rep["provenance"]["parameter_set"]["values"]
    today = json.loads(json.dumps({"findings": {m: reproduce.paper_checks.check_findings(r, base)
                                                for m, r in rep["results"].items()},
                                   **reproduce.distances(rep)}))
    problems = []
    if not same_json(json.loads((path / "reproduction.json").read_text(encoding="utf-8")),
                     today):
        problems.append(f"{path.relative_to(root)}/reproduction.json is not what its store "
                        "gives today")
    committed = (path / "reproduction.md").read_text(encoding="utf-8")
    command = re.search(r"^Regenerate: `(.*)`$", committed, re.MULTILINE)
    calibration = re.search(r"--calibration (\S+)", command.group(1)) if command else None
    page = None
    if calibration:
        md = root / calibration.group(1).rstrip("`") / "calibration.md"
        page = md.read_text(encoding="utf-8") if md.exists() else f"(no {md} found)"
    text = reproduce.markdown(rep, None, page, command.group(1) if command else "")
    if _without_jumps(committed) != text:
        problems.append(f"{path.relative_to(root)}/reproduction.md is not what its store gives "
                        "today (outside its physics-or-numerics section)")
    return problems


def _without_jumps(text: str) -> str:
    """The page without its "## Physics or numerics?" section."""
    return re.sub(r"## Physics or numerics\?\n.*?(?=^## |^Figures \(RMS)", "", text,
                  flags=re.MULTILINE | re.DOTALL)


def _check_calibration(path: Path, root: Path) -> list[str]:
    """calibration.md and .csv against the landscape of the committed points."""
    with tempfile.TemporaryDirectory(prefix="regenerate-check-") as tmp:
        shutil.copytree(path / calibrate.POINTS, Path(tmp) / calibrate.POINTS)
        calibrate.calibrate(Path(tmp), [], 5, CALIBRATION_STEPS, progress=False)
        return [f"{(path / name).relative_to(root)} is not what its points give today"
                for name in (calibrate.PAGE, calibrate.TABLE)
                if (path / name).read_text(encoding="utf-8")
                != (Path(tmp) / name).read_text(encoding="utf-8")]
