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
from pathlib import Path

from firetruck_core.parameters import SPEC_BY_NAME
from firetruck_core.response import STATUSES

from compare.analysis import paper
from compare import store
from firetruck_core.files import save_figure, write_text
from compare.analysis.agreement import agreement
from firetruck_core.jsonio import jsonable, text_infinity
from compare.analysis.designs import level_value
from compare.reports import figures as figures_
from compare.reports.markdown import fraction as _f, number as _g, table as _table
from compare.analysis.sensitivity import (THRESHOLDS, analyze_table, dominant_set, most_sensitive,
                          uncertain_steps)

REPORT_MD, REPORT_JSON, RMS_PNG, SI_PNG = "report.md", "report.json", "rms.png", "si.png"
STYLES = ("-", "--", ":", "-.")  # the reference solid, then dashed...: visible where they coincide
# The outputs a study can be analysed by (firetruck_core.metrics.METRICS): what each is, its unit.
OUTPUTS = {"rms": ("the spec's RMS of x_m''", "m/s²"),
           "rms_wk": ("the ISO 2631-1 Wk-weighted RMS of x_m''", "m/s²"),
           "vdv_wk": ("the Wk-weighted vibration dose value of x_m''", "m/s^1.75"),
           "crest_wk": ("the crest factor of the Wk-weighted x_m'' (peak over RMS)", "1"),
           "peak": ("the largest |x_m''|", "m/s²")}


def model_label(model: str, plan: dict) -> str:
    """A model as the report names it: a truck with its kinematics, a model of yours by name."""
    kinematics = plan["kinematics"].get(model)
    return f"{model} ({kinematics} kinematics)" if kinematics else model


def output_line(output: str, outputs, trucks: bool, own: dict | None = None) -> str:
    """The report's line saying which output was analysed (and which others the store has);
    `own`: what a model of yours declares of its output (name, unit)."""
    own = own or {}
    mine = ", ".join(x for x in (own.get("output"), own.get("output_unit")) if x)
    what = (f"{OUTPUTS[output][0]}, {OUTPUTS[output][1]}" if trucks
            else f"the model's value: {mine}" if mine else "the model's value")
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
    ref = plan["models"][0]
    agreements = [agreement(results[ref], results[m], (ref, m)) for m in plan["models"][1:]]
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
    """The `report --json` object."""
    results = report["results"]
    return jsonable({
        "models": {m: {p: {"si_worst": r["si_worst"], "membership": r["membership"],
                           "failed": r["failed"]}
                       for p, r in by_param.items()}
                   for m, by_param in results.items()},
        "most_sensitive": {m: most_sensitive(by_param) for m, by_param in results.items()},
        "agreement": report["agreement"],
        "agreements": report["agreements"],
        "paper": ({p: {"si_worst": si, "membership": mem}
                   for p, (si, mem) in paper.TABLE2.items()} if report["trucks"] else None),
        "missing_runs": report["missing"],
        "in_progress": report["in_progress"],
        "output": report["output"],
        "uncertain_steps": report["uncertain"]["steps"] if report["uncertain"] else None,
        "runs": report["runs"],
    }, text_infinity)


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
    y = symbol(output)
    lines = [
        f"# OAT sweep report: {report['directory']}", "",
        f"- Parameter set: {pset['name']}" + (f" ({pset['citation']})" if pset["citation"] else ""),
        "- Models: " + ", ".join(model_label(m, plan) for m in plan["models"])
        + " (the first is the reference)" * (len(plan["models"]) > 1),
        f"- Parameters: {len(plan['params'])}; levels: {len(levels)} from {levels[0]} % to "
        f"{levels[-1]} % of the base value",
        f"- Runs: {runs_line(report['rows'])}"
        + (f", **{report['missing']} missing (sweep incomplete)**" if report["missing"] else ""),
        f"- Created {prov['created']}, git revision {prov['git_revision'] or 'unknown'}",
        output_line(output, report["outputs"], report["trucks"], declared(report)),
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
            lines += [f"Most sensitive parameter: `{top}` (set 4 membership "
                      f"{_f(by_param[top]['membership'][3])})"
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
    lines += uncertain_section(report["uncertain"], output)
    lines += ["", "## Figures", "", f"![{y} against parameter value]({RMS_PNG})", "",
              f"![SI per step with the set thresholds]({SI_PNG})"]
    if report["trucks"]:
        lines += ["", f"The paper's numbers: {paper.CITATION}."]
    return "\n".join(lines) + "\n"


# --- Figures ----------------------------------------------------------------------------

def _values(prov: dict, param: str, levels) -> list[float]:
    p0 = prov["parameter_set"]["values"][param]
    return [level_value(p0, level) for level in levels]


def declared(report: dict) -> dict:
    """What the reference model declares of itself in the store (a user's model: `units`,
    `output`, `output_unit`; empty for the trucks, whose units are the spec's)."""
    prov = report["provenance"]
    return {} if report["trucks"] else prov["settings"][prov["plan"]["models"][0]]


def unit_of(param: str, report: dict) -> str | None:
    """A parameter's unit: the spec's for the trucks, the model's own declaration otherwise."""
    if report["trucks"]:
        return SPEC_BY_NAME[param].unit if param in SPEC_BY_NAME else None
    return declared(report).get("units", {}).get(param)


def output_label(report: dict) -> str:
    """The output axis' label: the trucks' metric and unit, or what a model declares."""
    output = report["output"]
    if report["trucks"]:
        return figures_.label(symbol(output), OUTPUTS[output][1])
    own = declared(report)
    return figures_.label(own.get("output", "output"), own.get("output_unit"))


def _axis(ax, report: dict, param: str, percent: bool) -> None:
    """The parameter axis: its label and unit (or % of the base value), readable ticks, the
    base value marked."""
    base = report["provenance"]["parameter_set"]["values"][param]
    if percent:
        ax.set_xlabel(f"{param} [% of the base value]", fontsize=8)
    else:
        ax.set_xlabel(figures_.label(param, unit_of(param, report)), fontsize=8)
        figures_.readable_ticks(ax, "x", base)
    ax.axvline(100.0 if percent else base, color="grey", lw=0.7, ls=":", label="base value")
    ax.tick_params(labelsize=7)


def _lines(report: dict, param: str):
    """(model, line style, its results for `param`) per model, the reference first."""
    models = report["provenance"]["plan"]["models"]
    return [(m, STYLES[i % len(STYLES)], report["results"][m][param])
            for i, m in enumerate(models)]


def rms_panel(report: dict, param: str, ax=None, *, percent: bool = False):
    """The output against one parameter's value, every model overlaid, failed runs marked.

    Parameters
    ----------
    report : dict
        `build`'s report.
    param : str
        A parameter of the study.
    ax : matplotlib.axes.Axes, optional
        Where to draw (a new figure if None).
    percent : bool
        x in percent of the base value instead of the value in its unit.

    Returns
    -------
    matplotlib.axes.Axes

    Example
    -------
    >>> ax = rms_panel(build("results/quick"), "k_rs")   # doctest: +SKIP
    """
    ax = figures_.new_axes(ax)
    for m, style, r in _lines(report, param):
        x = r["levels"] if percent else _values(report["provenance"], param, r["levels"])
        ax.plot(x, [float("nan") if y is None else y for y in r["rms"]], style, label=m, lw=1.2)
        bad = [xi for xi, y in zip(x, r["rms"]) if y is None]
        if bad:
            ax.plot(bad, [0] * len(bad), "x", color="red", ms=3,
                    transform=ax.get_xaxis_transform(), label=f"{m} failed")
    _axis(ax, report, param, percent)
    ax.set_ylabel(output_label(report), fontsize=8)
    return ax


def si_panel(report: dict, param: str, ax=None, *, percent: bool = False):
    """SI per step against the step's start value, the set thresholds drawn.

    Parameters
    ----------
    report, param, ax, percent
        As for `rms_panel`.

    Returns
    -------
    matplotlib.axes.Axes

    Example
    -------
    >>> ax = si_panel(build("results/quick"), "k_rs")   # doctest: +SKIP
    """
    ax = figures_.new_axes(ax)
    for m, style, r in _lines(report, param):
        starts = r["levels"][:-1]  # a step drawn at its start p_i
        x = starts if percent else _values(report["provenance"], param, starts)
        ax.plot(x, [float("nan") if s is None else min(s, 1e6) for s in r["si"]], style,
                label=m, lw=1.0)
    for threshold in THRESHOLDS:
        ax.axhline(threshold, color="grey", lw=0.7, ls="--")
    ax.set_yscale("symlog", linthresh=0.01)  # SI spans 0 to 100s: linear near 0
    ax.set_ylim(bottom=0)
    _axis(ax, report, param, percent)
    ax.set_ylabel(f"SI [% of {symbol(report['output'])} per 1 % step]", fontsize=8)
    return ax


def _figure(report: dict, panel, *, percent: bool, legend_title: str | None = None):
    fig, axes = figures_.grid(len(report["provenance"]["plan"]["params"]))
    for ax, p in zip(axes, report["provenance"]["plan"]["params"]):
        panel(report, p, ax, percent=percent)
        ax.set_title(p, fontsize=9)
    figures_.legend(axes[0], fontsize=7, title=legend_title, title_fontsize=7)
    return fig


def rms_figure(report: dict, *, percent: bool = False):
    """`rms_panel` for every parameter of the study, in one Figure.

    Parameters
    ----------
    report : dict
        `build`'s report.
    percent : bool
        x in percent of the base value.

    Returns
    -------
    matplotlib.figure.Figure

    Example
    -------
    >>> fig = rms_figure(build("results/quick"))   # doctest: +SKIP
    """
    return _figure(report, rms_panel, percent=percent)


def si_figure(report: dict, *, percent: bool = False):
    """`si_panel` for every parameter of the study, in one Figure.

    Parameters
    ----------
    report : dict
        `build`'s report.
    percent : bool
        x in percent of the base value.

    Returns
    -------
    matplotlib.figure.Figure

    Example
    -------
    >>> fig = si_figure(build("results/quick"))   # doctest: +SKIP
    """
    return _figure(report, si_panel, percent=percent,
                   legend_title=f"sets at SI = {', '.join(f'{t:g}' for t in THRESHOLDS)}")


def figures(report: dict, directory, *, dpi: float = figures_.DPI,
            style: str | None = None) -> list[Path]:
    """Write rms.png and si.png into `directory` (atomically), at `dpi`, in `style`."""
    paths = []
    with figures_.styled(style):
        for name, make in ((RMS_PNG, rms_figure), (SI_PNG, si_figure)):
            paths.append(Path(directory) / name)
            save_figure(make(report), paths[-1], dpi=dpi, close=False)
    return paths


def write(directory, output: str = "rms", *, dpi: float = figures_.DPI,
          style: str | None = None) -> tuple[dict, str]:
    """Build the report of the store at `directory` (of `output`) and write its files there
    (figures at `dpi`, in matplotlib style `style`)."""
    report = build(directory, output)
    text = markdown(report)
    directory = Path(directory)
    write_text(directory / REPORT_MD, text)
    write_text(directory / REPORT_JSON,
                       json.dumps(to_json(report), indent=1, allow_nan=False) + "\n")
    figures(report, directory, dpi=dpi, style=style)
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
