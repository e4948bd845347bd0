"""The report of a sweep store: Table-2-style tables, agreement, the paper beside ours, figures.

`build(directory)` reads the store and computes everything (a plain dict);
`to_json`, `markdown` and `figures` present it; `write(directory)` writes
report.md, report.json, rms.png and si.png into the store, each atomically as
the store's own files (a full disk or an unwritable file: StoreWriteError, the
previous file intact). A store that a sweep is writing into may be reported:
the report says so (`in_progress`, the writer's host, pid and start).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from firetruck_core.parameters import SPEC_BY_NAME
from firetruck_core.response import STATUSES

from compare.analysis import paper
from compare import store
from compare.reports import mpl
from firetruck_core.files import save_figure, write_text
from compare.analysis.agreement import agreement
from firetruck_core.jsonio import jsonable, text_infinity
from compare.analysis.designs import level_value
from compare.analysis.sensitivity import (THRESHOLDS, analyze_table, dominant_set, most_sensitive,
                          uncertain_steps)

REPORT_MD, REPORT_JSON, RMS_PNG, SI_PNG = "report.md", "report.json", "rms.png", "si.png"
STYLES = ("-", "--")  # first model solid, second dashed: visible where they coincide
# The outputs a study can be analysed by (firetruck_core.metrics.METRICS): what each is, its unit.
OUTPUTS = {"rms": ("the spec's RMS of x_m''", "m/s²"),
           "rms_wk": ("the ISO 2631-1 Wk-weighted RMS of x_m''", "m/s²"),
           "vdv_wk": ("the Wk-weighted vibration dose value of x_m''", "m/s^1.75"),
           "crest_wk": ("the crest factor of the Wk-weighted x_m'' (peak over RMS)", "1"),
           "peak": ("the largest |x_m''|", "m/s²")}


def output_line(output: str, outputs, trucks: bool) -> str:
    """The report's line saying which output was analysed (and which others the store has)."""
    what = f"{OUTPUTS[output][0]}, {OUTPUTS[output][1]}" if trucks else "the model's value"
    others = [o for o in outputs if o != output]
    return (f"- Output analysed: `{output}` ({what})"
            + (f"; the store also holds {', '.join(f'`{o}`' for o in others)} "
               "(`report --output NAME`)" if others else ""))


def symbol(output: str) -> str:
    """The output's name in the report's formulas: RMS (the spec's) or the metric's name."""
    return "RMS" if output == "rms" else output


def build(directory, output: str = "rms") -> dict:
    """Everything the report says of the OAT store at `directory`, of `output` (one of the
    store's outputs: the spec's RMS by default)."""
    in_progress = store.writer(directory)  # before reading: a snapshot of a running sweep
    provenance = store.read_provenance(directory)
    if "design" in provenance:
        raise store.StoreError(f"{directory} holds a global study ({provenance['design']['method']}"
                               "): read it with compare.GlobalResult or python -m compare report")
    table = store.table_of(provenance)
    column = table.column(output)
    rows = store.read_rows(directory, provenance)
    plan = provenance["plan"]
    results = analyze_table(rows, plan["models"], plan["params"], plan["levels"], column)
    pair = plan["models"][:2]
    return {
        "directory": str(directory),
        "provenance": provenance,
        "output": output,
        "outputs": table.outputs,
        "trucks": table.trucks,
        "rows": rows,
        "results": results,
        "in_progress": in_progress,
        # The runs' error estimates are of their RMS (the model's output): other outputs
        # are not judged.
        "uncertain": (uncertain_steps(rows, plan["models"], plan["params"], plan["levels"])
                      if output == "rms" else None),
        "agreement": (agreement(results[pair[0]], results[pair[1]], tuple(pair))
                      if len(pair) == 2 else None),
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
    """The `report --json` object."""
    results = report["results"]
    return jsonable({
        "models": {m: {p: {"si_worst": r["si_worst"], "membership": r["membership"],
                           "failed": r["failed"]}
                       for p, r in by_param.items()}
                   for m, by_param in results.items()},
        "most_sensitive": {m: most_sensitive(by_param) for m, by_param in results.items()},
        "agreement": report["agreement"],
        "paper": {p: {"si_worst": si, "membership": mem}
                  for p, (si, mem) in paper.TABLE2.items()},
        "missing_runs": report["missing"],
        "in_progress": report["in_progress"],
        "output": report["output"],
        "uncertain_steps": report["uncertain"]["steps"] if report["uncertain"] else None,
        "runs": report["runs"],
    }, text_infinity)


# --- Markdown ---------------------------------------------------------------------------

def _g(x, digits=4) -> str:
    if x is None:
        return "–"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return f"{x:.{digits}g}"


def _f(x) -> str:
    return "–" if x is None else f"{x:.3f}"


def _table(header, rows) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(map(str, r)) + " |" for r in rows]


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


def agreement_table(agr: dict, output: str = "rms") -> list[str]:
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


def uncertain_section(uncertain: dict | None, output: str = "rms") -> list[str]:
    """The steps whose fuzzy set could change within the runs' error estimates (None: not
    judged, the estimates are of the RMS and `output` is another)."""
    lines = ["", "## Steps whose set could change within the error estimates", ""]
    if uncertain is None:
        return lines + [f"Not judged: the runs' error estimates are of their RMS, not of "
                        f"{output}."]
    steps, judged, not_judged = uncertain["steps"], uncertain["judged"], uncertain["not_judged"]
    lines += [f"{len(steps)} of {judged} steps with error estimates (SI from RMS (1 +- "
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
    prov, results, agr = report["provenance"], report["results"], report["agreement"]
    plan, pset = prov["plan"], prov["parameter_set"]
    levels, output = plan["levels"], report["output"]
    y = symbol(output)
    lines = [
        f"# OAT sweep report: {report['directory']}", "",
        f"- Parameter set: {pset['name']}" + (f" ({pset['citation']})" if pset["citation"] else ""),
        "- Models: " + ", ".join(f"{m} ({plan['kinematics'][m]} kinematics)"
                                  for m in plan["models"]),
        f"- Parameters: {len(plan['params'])}; levels: {len(levels)} from {levels[0]} % to "
        f"{levels[-1]} % of the base value",
        f"- Runs: {runs_line(report['rows'])}"
        + (f", **{report['missing']} missing (sweep incomplete)**" if report["missing"] else ""),
        f"- Created {prov['created']}, git revision {prov['git_revision'] or 'unknown'}",
        output_line(output, report["outputs"], report["trucks"]),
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
        lines += ["", f"## {m} ({plan['kinematics'][m]} kinematics)", ""]
        if top:
            lines += [f"Most sensitive parameter: `{top}` (set 4 membership "
                      f"{_f(by_param[top]['membership'][3])})"
                      + ("; the paper's is `s_rs` (0.7)." if top in paper.TABLE2
                         and output == "rms" else "."), ""]
        elif any(r["membership"] is not None for r in by_param.values()):
            ok = [x for r in by_param.values() for x in r["rms"] if x is not None]
            why = f"every {y} is zero" if ok and not any(ok) else "every SI is 0"
            lines += [f"No sensitive parameter: {why} (nothing changes from step to step).", ""]
        lines += model_table(by_param, with_paper=output == "rms")
        lines += uncertain_runs_lines(report["runs"][m])
    if agr:
        a, b = agr["models"]
        lines += ["", f"## Agreement: {b} against {a}", "",
                  f"Steps in the same fuzzy set: {_f(agr['same_set_fraction'])} of "
                  f"{agr['steps_compared']}; largest {y} relative difference "
                  f"{_g(agr['max_rms_rel_diff'], 3)}; worst parameter (largest membership "
                  f"difference): `{agr['worst_param']}`.", ""]
        lines += agreement_table(agr, output)
    lines += uncertain_section(report["uncertain"], output)
    lines += ["", "## Figures", "", f"![{y} against parameter value]({RMS_PNG})", "",
              f"![SI per step with the set thresholds]({SI_PNG})", "",
              f"The paper's numbers: {paper.CITATION}."]
    return "\n".join(lines) + "\n"


# --- Figures ----------------------------------------------------------------------------

def _grid(n: int):
    mpl.configure()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    ncols = min(4, n)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(3.4 * ncols, 2.6 * nrows), layout="constrained")
    FigureCanvasAgg(fig)  # Agg, whatever pyplot's backend is
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes


def _values(prov: dict, param: str, levels) -> list[float]:
    p0 = prov["parameter_set"]["values"][param]
    return [level_value(p0, level) for level in levels]


def _title(param: str) -> str:
    """A panel's title: the parameter and its unit (a user model's parameter has none)."""
    return f"{param} [{SPEC_BY_NAME[param].unit}]" if param in SPEC_BY_NAME else param


def _save(fig, path: Path) -> None:
    """Save a figure through the one file layer (atomically)."""
    save_figure(fig, path, dpi=100, close=False)


def _panels(report: dict, ylabel: str):
    """A figure with one panel per parameter (titled, labelled), and for each panel its
    parameter and, per model, its line style and results."""
    prov, results = report["provenance"], report["results"]
    params, models = prov["plan"]["params"], prov["plan"]["models"]
    fig, axes = _grid(len(params))
    panels = []
    for ax, p in zip(axes, params):
        ax.set_title(_title(p), fontsize=9)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.tick_params(labelsize=7)
        panels.append((ax, p, [(m, style, results[m][p]) for m, style in zip(models, STYLES)]))
    return fig, panels


def rms_figure(report: dict):
    """The output against parameter value, one panel per parameter, models overlaid (a
    Figure)."""
    prov, output = report["provenance"], report["output"]
    fig, panels = _panels(report, f"{symbol(output)} [{OUTPUTS[output][1]}]"
                          if report["trucks"] else "output")
    for ax, p, lines in panels:
        for m, style, r in lines:
            x = _values(prov, p, r["levels"])
            ax.plot(x, [float("nan") if y is None else y for y in r["rms"]], style, label=m,
                    lw=1.2)
            bad = [xi for xi, y in zip(x, r["rms"]) if y is None]
            if bad:
                ax.plot(bad, [0] * len(bad), "x", color="red", ms=3,
                        transform=ax.get_xaxis_transform(), label=f"{m} failed")
    mpl.legend(panels[0][0], fontsize=7)
    return fig


def si_figure(report: dict):
    """SI per step against the step's start value, the set thresholds drawn (a Figure)."""
    fig, panels = _panels(report, "SI")
    for ax, p, lines in panels:
        for m, style, r in lines:
            x = _values(report["provenance"], p, r["levels"][:-1])  # a step at its start p_i
            ax.plot(x, [float("nan") if s is None else min(s, 1e6) for s in r["si"]], style,
                    label=m, lw=1.0)
        for t in THRESHOLDS:
            ax.axhline(t, color="grey", lw=0.7, ls="--")
        ax.set_yscale("symlog", linthresh=0.01)  # SI spans 0 to 100s: linear near 0
        ax.set_ylim(bottom=0)
    mpl.legend(panels[0][0], fontsize=7,
               title=f"sets at SI = {', '.join(f'{t:g}' for t in THRESHOLDS)}",
               title_fontsize=7)
    return fig


def figures(report: dict, directory) -> list[Path]:
    """Write rms.png and si.png into `directory` (atomically)."""
    paths = []
    for name, make in ((RMS_PNG, rms_figure), (SI_PNG, si_figure)):
        paths.append(Path(directory) / name)
        _save(make(report), paths[-1])
    return paths


def write(directory, output: str = "rms") -> tuple[dict, str]:
    """Build the report of the store at `directory` (of `output`) and write its files there."""
    report = build(directory, output)
    text = markdown(report)
    directory = Path(directory)
    write_text(directory / REPORT_MD, text)
    write_text(directory / REPORT_JSON,
                       json.dumps(to_json(report), indent=1, allow_nan=False) + "\n")
    figures(report, directory)
    return report, text



def report_command(directory: str, output: str) -> str:
    """The command that prints the report of the store at `directory` (of `output`)."""
    import shlex

    return (f"python -m compare report {shlex.quote(directory)}"
            + (f" --output {output}" if output != "rms" else ""))


def summary_line(report: dict, command: str) -> str:
    """A study's summary in one line: the most sensitive parameter of each model by the
    report's output, and the command for the whole report."""
    results, output = report["results"], report["output"]
    tops = {m: most_sensitive(by_param) for m, by_param in results.items()}
    return (f"most sensitive by {output}: "
            + "; ".join(f"{m} {top} (set 4 membership "
                        f"{results[m][top]['membership'][3]:.3f})" if top
                        else f"{m} none" for m, top in tops.items())
            + uncertain_note(report["runs"]) + f"; the report: {command}")


def uncertain_note(runs: dict) -> str:
    """"; N uncertain runs (MODEL n, ...)" for a summary line, or "" without any."""
    counts = {m: r["uncertain"] for m, r in runs.items() if r["uncertain"]}
    if not counts:
        return ""
    return (f"; {sum(counts.values())} uncertain runs ("
            + ", ".join(f"{m} {n}" for m, n in counts.items()) + ")")
