"""Reproduce the paper: its study on both models, checked against Table 2 and its findings.

    python -m compare reproduce --out DIR [--model both|analytic|mbs] [--levels 1:200:1]
                                [--jobs N] [--quiet] [--calibration CAL_DIR]

The command runs the paper's study (spec section 7) into DIR/study (a sweep
store, so an interrupted reproduction resumes; options as for `sweep`) with the
analytic model in the paper's small-angle form and the MBS; then
`write_reproduction` writes the standard report there, and DIR/reproduction.md:

- our Table 2 per model beside the paper's, per parameter: SI worst, the four
  memberships and whether the dominant set agrees;
- the distance to Table 2 (`paper_checks.membership_distance`) per model,
  beside the trivial baselines;
- each headline finding of the paper checked with our numbers;
- physics or numerics: the steps of the analytic study that jump most, rerun at
  other tolerances and simulated times, so a reader can tell a real sensitivity
  from a numerical one;
- with --calibration, the best points of a road calibration (compare.studies.calibrate).
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

from firetruck_core import OutputGrid

from compare.analysis import paper_checks
from compare.reports import oat as report
from compare.reports.markdown import number
from compare.analysis.paper import CITATION, TABLE2
from compare.engine import models
from compare.engine.plan import Plan
from compare.analysis.sensitivity import dominant_set, step_si
from firetruck_core.files import write_text

# Settings for the physics-or-numerics check: (label, Settings options over the study's).
# The accuracy sets both paths' tolerances (the explicit rtol, the stiff continuation's).
JUMP_VARIANTS = (
    ("the study's setting (50 s)", {}),
    ("accuracy 1e-4", {"accuracy": 1e-4}),
    ("accuracy 1e-7", {"accuracy": 1e-7}),
    ("25 s simulated", {"grid": OutputGrid(t_end=25.0)}),
    ("100 s simulated", {"grid": OutputGrid(t_end=100.0)}),
)


def jumps(results: dict, top: int, window: int = 5) -> list[tuple[str, int, int, float]]:
    """The `top` steps that jump most above their neighbourhood: (param, level_i, level_next, SI).

    A step's jump is its SI over the median SI of the `window` steps on either
    side; only steps that matter for the sets (SI > 0.6) are candidates.
    """
    scored = []
    for p, r in results.items():
        si = r["si"]
        for i, x in enumerate(si):
            if x is None or not math.isfinite(x) or x <= 0.6:
                continue
            around = [y for y in si[max(0, i - window):i] + si[i + 1:i + 1 + window]
                      if y is not None and math.isfinite(y)]
            if around:
                scored.append((x / max(statistics.median(around), 1e-12), x, p,
                               r["levels"][i], r["levels"][i + 1]))
    scored.sort(reverse=True)
    return [(p, i, j, x) for _, x, p, i, j in scored[:top]]


def jump_check(results: dict, base, options: dict, top: int = 5) -> list[dict]:
    """The analytic steps that jump most, recomputed under the JUMP_VARIANTS settings."""
    rows = []
    for p, i, j, si in jumps(results, top):
        row = {"param": p, "levels": (i, j), "values": (i / 100 * base[p], j / 100 * base[p]),
               "si": {}}
        for label, changes in JUMP_VARIANTS:
            settings = models.make_settings("analytic", **{**options, **changes})
            a = models.simulate("analytic", base.replace({p: base[p] * i / 100}), settings)
            b = models.simulate("analytic", base.replace({p: base[p] * j / 100}), settings)
            row["si"][label] = (step_si(a.rms, b.rms, j - i) if a.ok and b.ok else None)
        rows.append(row)
    return rows


def _fmt(x, digits=3) -> str:
    return "failed" if x is None else number(x, digits)


def markdown(rep: dict, jump_rows: list[dict] | None, calibration: str | None,
             command: str) -> str:
    """reproduction.md: the study, its distance to Table 2 beside the baselines (over the
    parameters run), Table 2 per model, the paper's findings, physics or numerics."""
    lines = _intro(rep["provenance"], command)
    lines += _distance_section(rep)
    for model, by_param in rep["results"].items():
        lines += _table2_section(model, by_param)
    base = rep["provenance"]["parameter_set"]["values"]
    for model, by_param in rep["results"].items():
        lines += _findings_section(model, paper_checks.check_findings(by_param, base))
    if jump_rows:
        lines += _jumps_section(jump_rows)
    if calibration:
        lines += ["## The road the paper omits", "", calibration, ""]
    lines += ["Figures (RMS against parameter value, SI with the set thresholds): "
              "`study/rms.png`, `study/si.png`.", ""]
    return "\n".join(lines)


def _intro(prov: dict, command: str) -> list[str]:
    base, levels = prov["parameter_set"]["values"], prov["plan"]["levels"]
    params = prov["plan"]["params"]
    run = "" if all(p in params for p in TABLE2) else (
        f" Parameters run: {len(params)} of the paper's {len(TABLE2)} "
        f"({', '.join(params)}); everything below is over these.")
    return ["# Reproduction of the paper's OAT study", "",
            f"Regenerate: `{command}`", "",
            f"Paper: {CITATION}.", "",
            f"Parameter set: {prov['parameter_set']['name']} "
            f"(A = {base['A']:g} m, lambda = {base['lambda']:g} m, v = {base['v']:g} km/h; "
            "the road is inferred, the paper does not print it). "
            f"Levels {levels[0]}..{levels[-1]} % ({len(levels)} levels)." + run, ""]


def distances(rep: dict) -> dict:
    """Per model its distance to Table 2, and the baselines, over the parameters run."""
    params = rep["provenance"]["plan"]["params"]
    return {"distance": {m: paper_checks.membership_distance(
                {p: r["membership"] for p, r in by_param.items()})
                for m, by_param in rep["results"].items()},
            "baselines": paper_checks.trivial_baselines(params),
            "params": [p for p in params if p in TABLE2]}


def _distance_section(rep: dict) -> list[str]:
    found = distances(rep)
    n = len(found["params"])
    over = "the parameters" if n == len(TABLE2) else f"the {n} parameters run"
    lines = ["## Distance to Table 2", "",
             f"Mean absolute difference of the four memberships, over {over} (0 = perfect; "
             "ours over those with memberships):", "", "| table | distance |", "|---|---|"]
    lines += [f"| ours, {model} | {_fmt(d)} |" for model, d in found["distance"].items()]
    lines += [f"| baseline: {name} | {_fmt(d)} |" for name, d in found["baselines"].items()]
    return lines + [""]


def _table2_section(model: str, by_param: dict) -> list[str]:
    lines = [f"## Table 2, {model} model beside the paper", "",
             "| param | SI worst ours | paper | set 1 ours / paper | set 2 | set 3 | set 4 "
             "| dominant set ours / paper | agrees | failed steps |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for p, r in by_param.items():
        si_p, m_p = TABLE2[p]
        m = r["membership"]
        cells = [f"{_fmt(m[k], 2) if m else '-'} / {m_p[k]:g}" for k in range(4)]
        dom, dom_p = dominant_set(m), dominant_set(m_p)
        lines.append(f"| {p} | {_fmt(r['si_worst'])} | {si_p:g} | " + " | ".join(cells)
                     + f" | {dom} / {dom_p} | {'yes' if dom == dom_p else 'no'} "
                       f"| {r['failed']} |")
    return lines + [""]


def _findings_section(model: str, findings: list[dict]) -> list[str]:
    agreed = sum(f["agrees"] for f in findings)
    lines = [f"## The paper's findings, checked on the {model} model "
             f"({agreed} of {len(findings)} agree)", "",
             "| finding (paper) | ours | agrees |", "|---|---|---|"]
    lines += [f"| {f['finding']} | {f['ours']} | {'yes' if f['agrees'] else 'no'} |"
              for f in findings]
    return lines + [""]


def _jumps_section(jump_rows: list[dict]) -> list[str]:
    labels = [label for label, _ in JUMP_VARIANTS]
    lines = ["## Physics or numerics?", "",
             "The steps of the analytic study whose SI jumps most above that of their "
             "neighbours (SI > 0.6 and largest SI / median SI of the ten steps around), "
             "each recomputed at other "
             "accuracies (the solver tolerances follow) and simulated times. An SI that stays put at "
             "a tighter accuracy is the model's, not the solver's; one that changes with "
             "the simulated time comes from a response that has not settled (transient "
             "or irregular motion), a property of the RMS over a fixed record.", "",
             "| param | step (values) | " + " | ".join(labels) + " |",
             "|---|---|" + "---|" * len(labels)]
    for j in jump_rows:
        v0, v1 = j["values"]
        lines.append(f"| {j['param']} | {v0:.4g} -> {v1:.4g} | "
                     + " | ".join(_fmt(j["si"][label]) for label in labels) + " |")
    return lines + [""]


STUDY_DIR = "study"  # the study's store, inside the reproduction's directory


def write_reproduction(out: Path, plan: Plan, calibration_dir=None, command: str = "") -> Path:
    """From the finished study in DIR/study: the report, DIR/reproduction.md and .json."""
    study = out / STUDY_DIR
    rep, _ = report.write(study)
    jump_rows = None
    if "analytic" in rep["results"]:
        options = {**plan.options_of("analytic"), "kinematics": plan.kinematics_of("analytic")}
        jump_rows = jump_check(rep["results"]["analytic"], plan.base, options)
    calibration = None
    if calibration_dir is not None:
        md = Path(calibration_dir) / "calibration.md"
        calibration = md.read_text() if md.exists() else f"(no {md} found)"
    path = out / "reproduction.md"
    write_text(path, markdown(rep, jump_rows, calibration,
                                command or "python -m compare reproduce"))
    write_text(out / "reproduction.json", json.dumps(
        {"findings": {m: paper_checks.check_findings(r, plan.base.to_dict())
                      for m, r in rep["results"].items()},
         **distances(rep)}, indent=1))
    return path
