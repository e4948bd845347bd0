"""The report of a sweep store: Table-2-style tables, agreement, the paper beside ours, figures.

`build(directory)` reads the store and computes everything (a plain dict);
`to_json`, `markdown` and `figures` present it; `write(directory)` writes
report.md, report.json, rms.png and si.png into the store (for the store's default output;
`report_files` names those of another: report-OUTPUT.md, report-OUTPUT.json,
OUTPUT.png, si-OUTPUT.png), each atomically as
the store's own files (a full disk or an unwritable file: StoreWriteError, the
previous file intact). A store that a sweep is writing into may be reported:
the report says so (`in_progress`, the writer's host, pid and start).
"""

from __future__ import annotations

import json
from pathlib import Path

from firetruck_core.response import STATUSES

from compare.analysis import paper
from compare import store
from firetruck_core.files import write_text
from compare.analysis.agreement import agreement
from firetruck_core.jsonio import jsonable, text_infinity
from compare.reports import figures as figures_
from compare.reports.oat_figures import RMS_PNG, SI_PNG, figure_files, figures  # noqa: F401 (the trucks' names, re-exported)
from compare.reports.outputs import describe, rename_keys, report_file, symbol
from compare.reports.markdown import fraction as _f, number as _g, table as _table
from compare.analysis.sensitivity import (analyze_table, dominant_set, most_sensitive,
                          uncertain_steps)

REPORT_MD, REPORT_JSON = "report.md", "report.json"



def model_label(model: str, plan: dict) -> str:
    """A model as the report names it: a truck with its kinematics, a model of yours by name."""
    kinematics = plan["kinematics"].get(model)
    return f"{model} ({kinematics} kinematics)" if kinematics else model


def output_line(described: dict, outputs) -> str:
    """The report's line saying which output was analysed, in its declared words (and which
    others the store has)."""
    what = ", ".join(x for x in (described["about"], described["unit"]) if x)
    others = [o for o in outputs if o != described["name"]]
    return (f"- Output analysed: `{described['name']}`" + (f" ({what})" if what else "")
            + (f"; the store also holds {', '.join(f'`{o}`' for o in others)} "
               "(`report --output NAME`)" if others else ""))


def reach(r: dict) -> str:
    """What a parameter's result reaches, in words: its set-4 membership, or, when no step
    reaches set 4, the highest set a step reaches and the worst SI."""
    mem = r["membership"]
    if mem[3] > 0:
        return f"set 4 membership {_f(mem[3])}"
    highest = max((i for i, x in enumerate(mem) if x > 0), default=0) + 1
    return (f"no step in set 4; its steps reach set {highest} at most (membership "
            f"{_f(mem[highest - 1])}), SI worst {_g(r['si_worst'])}")


def build(directory, output: str | None = None) -> dict:
    """Everything the report says of the OAT store at `directory`, of `output` (one of the
    store's outputs: the spec's RMS by default)."""
    in_progress = store.writer(directory)  # before reading: a snapshot of a running sweep
    provenance = store.read_provenance(directory)
    if store.is_global(provenance):
        raise store.StoreError(f"{directory} holds a global study ({provenance['design']['method']}"
                               "): read it with compare.GlobalResult or python -m compare report")
    table = store.table_of(provenance)
    column = table.column(output)
    output = output or table.outputs[0]
    rows = store.read_rows(directory, provenance)
    plan = provenance["plan"]
    results = analyze_table(rows, plan["models"], plan["params"], plan["levels"], column)
    ref = plan["models"][0]
    agreements = [agreement(results[ref], results[m], (ref, m)) for m in plan["models"][1:]]
    return {
        "directory": str(directory),
        "provenance": provenance,
        "output": output,
        "described": describe(provenance, output, table.trucks),
        "outputs": table.outputs,
        "trucks": table.trucks,
        "rows": rows,
        "results": results,
        "in_progress": in_progress,
        # The runs' error estimates are of their default output (the first): other outputs
        # are not judged.
        "uncertain": (uncertain_steps(rows, plan["models"], plan["params"], plan["levels"],
                                      column) if output == table.outputs[0] else None),
        # every model against the first, the reference; "agreement" the first of them
        "agreements": agreements,
        "agreement": agreements[0] if agreements else None,
        "missing": len(plan["models"]) * len(plan["params"]) * len(plan["levels"]) - len(rows),
        "runs": run_counts(rows, plan["models"], len(plan["params"]) * len(plan["levels"])),
    }


def run_counts(rows, models, per_model: int) -> dict:
    """Per model: its runs by status (ok, uncertain: a result whose accuracy check did not
    reach the accuracy asked for, failed), the runs missing, and the largest error estimate
    of an uncertain run (None without one)."""
    out = {}
    for m in models:
        mine = [r for r in rows if r["model"] == m]
        counts = {status: sum(r["status"] == status for r in mine) for status in STATUSES}
        estimates = [r["error_estimate"] for r in mine if r["status"] == "uncertain"]
        out[m] = {**counts, "missing": per_model - len(mine),
                  "largest_uncertain_estimate": max(estimates, default=None)}
    return out


def runs_line(rows) -> str:
    """How many runs are on disk, by status."""
    counts = {status: sum(r["status"] == status for r in rows) for status in STATUSES}
    return (f"{len(rows)} on disk ({counts['ok']} ok"
            + (f", {counts['uncertain']} uncertain" if counts["uncertain"] else "")
            + f", {counts['failed']} failed)")


def to_json(report: dict) -> dict:
    """The `report --json` object: its keys name the output analysed (``output``,
    ``output_unit``; ``max_OUTPUT_rel_diff``), ``paper`` only where the paper applies (the
    trucks' RMS)."""
    results = report["results"]
    out = jsonable({
        "models": {m: {p: {"si_worst": r["si_worst"], "membership": r["membership"],
                           "failed": r["failed"]}
                       for p, r in by_param.items()}
                   for m, by_param in results.items()},
        "most_sensitive": {m: most_sensitive(by_param) for m, by_param in results.items()},
        "agreement": report["agreement"],
        "agreements": report["agreements"],
        **({"paper": {p: {"si_worst": si, "membership": mem}
                      for p, (si, mem) in paper.TABLE2.items()}} if report["trucks"] else {}),
        "missing_runs": report["missing"],
        "in_progress": report["in_progress"],
        "output": report["output"],
        "output_unit": report["described"]["unit"],
        "uncertain_steps": report["uncertain"]["steps"] if report["uncertain"] else None,
        "runs": report["runs"],
    }, text_infinity)
    return rename_keys(out, report["output"])


# --- Markdown ---------------------------------------------------------------------------

def model_table(results: dict, with_paper: bool = True) -> list[str]:
    """Ours in the paper's Table 2 layout, with the paper's numbers beside them (none for a
    parameter the paper does not have: a user model's; none at all `with_paper` False: the
    paper's are of the RMS)."""
    rows = []
    for p, r in results.items():
        mem = r["membership"] or [None] * 4
        ours = [f"`{p}`", _g(r["si_worst"]), *map(_f, mem), f"{r['failed']}/{r['steps']}"]
        if not with_paper:
            rows.append([*ours, dominant_set(r["membership"]) or "–"])
            continue
        si_p, mem_p = paper.TABLE2.get(p, (None, [None] * 4))
        rows.append([*ours, _g(si_p), *(_g(x) for x in mem_p),
                     f"{dominant_set(r['membership']) or '–'} / "
                     f"{dominant_set(mem_p) if p in paper.TABLE2 else '–'}"])
    header = ["param", "SI worst", "set 1", "set 2", "set 3", "set 4", "failed steps"]
    if not with_paper:
        return _table([*header, "dominant"], rows)
    return _table([*header, "paper SI worst", "paper 1", "paper 2", "paper 3", "paper 4",
                   "dominant (ours / paper)"], rows)


def agreement_table(agr: dict, output: str | None = None) -> list[str]:
    rows = []
    for p, r in agr["params"].items():
        a, b = r["dominant"]
        agrees = {True: "yes", False: "**no**", None: "–"}[r["dominant_agrees"]]
        rows.append([f"`{p}`", _g(r["max_rms_rel_diff"], 3), _g(r["max_abs_si_diff"], 3),
                     _f(r["max_membership_diff"]), f"{a or '–'} / {b or '–'}", agrees,
                     _f(r["same_set_fraction"])])
    header = ["param", f"max {symbol(output)} rel. diff", "max abs SI diff", "max membership diff",
              "dominant set", "agrees", "steps in same set"]
    return _table(header, rows)


def uncertain_section(uncertain: dict | None, output: str | None = None,
                      default: str = "RMS", y: str = "RMS") -> list[str]:
    """The steps whose fuzzy set could change within the runs' error estimates (None: not
    judged, the estimates are of the `default` output and `output` is another)."""
    lines = ["", "## Steps whose set could change within the error estimates", ""]
    if uncertain is None:
        return lines + [f"Not judged: the runs' error estimates are of their {default}, not "
                        f"of {output}."]
    steps, judged, not_judged = uncertain["steps"], uncertain["judged"], uncertain["not_judged"]
    lines += [f"{len(steps)} of {judged} steps with error estimates (SI from {y} (1 +- "
             "error_estimate) spans more than one set)"
             + (f"; {not_judged} steps have a run without an error estimate and are not "
                "judged" if not_judged else "") + "."]
    if steps:
        lines += [""] + _table(
            ["model", "param", "step (%)", "SI", "SI low", "SI high", "sets"],
            [[s["model"], f"`{s['param']}`", f"{s['level_pct']}-{s['level_next']}", _g(s["si"]),
              _g(s["si_low"]), _g(s["si_high"]), f"{s['sets'][0]}-{s['sets'][1]}"]
             for s in steps])
    return lines


def flag_line(agr: dict) -> str:
    """The verdict on a pair: flagged when its output differs by more than can move an SI
    across a set threshold."""
    if not agr.get("flagged"):
        return ""
    return (f" **Flagged: the models disagree** (largest relative difference "
            f"{_g(agr['max_rms_rel_diff'], 3)} > {agr['flag_rtol']:g}, enough to move an SI "
            "across a set threshold).")


def uncertain_runs_lines(runs: dict) -> list[str]:
    """What a model's section says of its uncertain runs (nothing without one)."""
    n = runs["uncertain"]
    if not n:
        return []
    return ["", f"{n} uncertain run{'s' if n > 1 else ''}: the accuracy check did not reach "
                "the accuracy asked for (largest error estimate "
                f"{_g(runs['largest_uncertain_estimate'], 3)}); their values are used with "
                "that error bar (below: the steps whose set could change within it)."]


def markdown(report: dict) -> str:
    prov, results = report["provenance"], report["results"]
    plan, pset = prov["plan"], prov["parameter_set"]
    levels, output = plan["levels"], report["output"]
    y = report["described"]["symbol"]
    lines = [
        f"# compare: OAT report of {report['directory']}", "",
        f"- Parameter set: {pset['name']}" + (f" ({pset['citation']})" if pset["citation"] else ""),
        "- Models: " + ", ".join(model_label(m, plan) for m in plan["models"])
        + " (the first is the reference)" * (len(plan["models"]) > 1),
        f"- Parameters: {len(plan['params'])}; levels: {len(levels)} from {levels[0]} % to "
        f"{levels[-1]} % of the base value",
        f"- Runs: {runs_line(report['rows'])}"
        + (f", **{report['missing']} missing (sweep incomplete)**" if report["missing"] else ""),
        f"- Created {prov['created']}, git revision {prov['git_revision'] or 'unknown'}",
        output_line(report["described"], report["outputs"]),
    ]
    if report["in_progress"] is not None:
        lines.append(f"- **In progress**: a sweep is writing into this store "
                     f"({store.describe_holder(report['in_progress'])}); this report is a "
                     "snapshot of the runs saved so far")
    lines += [
        "",
        f"SI_i = 100 |{y}(p_i+1) - {y}(p_i)| / {y}(p_i) per 1 % step; sets: 1 SI <= 0.1, "
        "2 0.1 < SI <= 0.6, 3 0.6 < SI < 2, 4 SI >= 2. Memberships are over the steps with "
        "an SI; steps with a failed run are excluded and counted (failed steps / steps).",
    ]
    steps = sorted({b - a for a, b in zip(levels, levels[1:])})
    if steps != [1]:
        lines[-1] += (f" Levels here are {', '.join(map(str, steps))} % apart: each SI is "
                      "divided by its step, so it stays per 1 %.")
    for m, by_param in results.items():
        top = most_sensitive(by_param)
        lines += ["", f"## {model_label(m, plan)}", ""]
        if top:
            lines += [f"Most sensitive parameter: `{top}` ({reach(by_param[top])})"
                      + ("; the paper's is `s_rs` (0.7)." if report["trucks"]
                         and output == "rms" else "."), ""]
        elif any(r["membership"] is not None for r in by_param.values()):
            ok = [x for r in by_param.values() for x in r["rms"] if x is not None]
            why = f"every {y} is zero" if ok and not any(ok) else "every SI is 0"
            lines += [f"No sensitive parameter: {why} (nothing changes from step to step).", ""]
        lines += model_table(by_param, with_paper=output == "rms" and report["trucks"])
        lines += uncertain_runs_lines(report["runs"][m])
    for agr in report["agreements"]:
        a, b = agr["models"]
        lines += ["", f"## Agreement: {b} against {a}", "",
                  f"Steps in the same fuzzy set: {_f(agr['same_set_fraction'])} of "
                  f"{agr['steps_compared']}; largest {y} relative difference "
                  f"{_g(agr['max_rms_rel_diff'], 3)}; worst parameter (largest membership "
                  f"difference): `{agr['worst_param']}`." + flag_line(agr), ""]
        lines += agreement_table(agr, output)
    default = report["outputs"][0]
    lines += uncertain_section(report["uncertain"], output,
                               "RMS" if default == "rms" else default, y)
    value_png, si_png = figure_files(report)
    lines += ["", "## Figures", "", f"![{y} against parameter value]({value_png})", "",
              f"![SI per step with the set thresholds]({si_png})"]
    if report["trucks"]:
        lines += ["", f"The paper's numbers: {paper.CITATION}."]
    return "\n".join(lines) + "\n"


def write(directory, output: str | None = None, *, dpi: float = figures_.DPI,
          style: str | None = None) -> tuple[dict, str]:
    """Build the report of the store at `directory` (of `output`) and write its files there
    (figures at `dpi`, in matplotlib style `style`)."""
    report = build(directory, output)
    text = markdown(report)
    directory = Path(directory)
    md, js = report_files(report)[:2]
    write_text(directory / md, text)
    write_text(directory / js, json.dumps(to_json(report), indent=1, allow_nan=False) + "\n")
    figures(report, directory, dpi=dpi, style=style)
    return report, text


def report_files(report: dict) -> list[str]:
    """The files `write` writes for this report: report.md, report.json and the figures
    for the store's default output; report-OUTPUT.md, report-OUTPUT.json, OUTPUT.png and
    si-OUTPUT.png for another, so that each output's report has its own."""
    return [report_file(REPORT_MD, report), report_file(REPORT_JSON, report),
            *figure_files(report)]



def report_command(directory: str, output: str | None) -> str:
    """The command that prints the report of the store at `directory` (of `output`; None:
    the default output)."""
    import shlex

    return (f"python -m compare report {shlex.quote(directory)}"
            + (f" --output {output}" if output not in (None, "rms") else ""))


def summary_line(report: dict, command: str) -> str:
    """A study's summary in one line: the most sensitive parameter of each model by the
    report's output, and the command for the whole report."""
    results, output = report["results"], report["output"]
    tops = {m: most_sensitive(by_param) for m, by_param in results.items()}
    return (f"most sensitive by {output}: "
            + "; ".join(f"{m} {top} ({_reach_short(results[m][top])})" if top
                        else f"{m} none" for m, top in tops.items())
            + uncertain_note(report["runs"]) + f"; the report: {command}")


def _reach_short(r: dict) -> str:
    """`reach` for a summary line (three decimals)."""
    mem = r["membership"]
    if mem[3] > 0:
        return f"set 4 membership {mem[3]:.3f}"
    highest = max((i for i, x in enumerate(mem) if x > 0), default=0) + 1
    return f"highest set {highest}, SI worst {_g(r['si_worst'])}"


def uncertain_note(runs: dict) -> str:
    """"; N uncertain runs (MODEL n, ...)" for a summary line, or "" without any."""
    counts = {m: r["uncertain"] for m, r in runs.items() if r["uncertain"]}
    if not counts:
        return ""
    return (f"; {sum(counts.values())} uncertain runs ("
            + ", ".join(f"{m} {n}" for m, n in counts.items()) + ")")
