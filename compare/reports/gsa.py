"""The report of a global (Morris or Sobol') store: indices, agreement, OAT beside, figures.

`build(directory, oat=None)` reads the store and computes everything (a plain
dict); `to_json`, `markdown` and `figure` present it; `write(directory)` writes
report.md, report.json and the figure (morris.png: the mu*-sigma plane;
sobol.png: S1 and ST bars) into the store.

The OAT fuzzy ranking is set beside the global one when an OAT store of the same
model is given (`oat`) or sits in the subdirectory `oat` of the global store.
"""

from __future__ import annotations

import json
from pathlib import Path

from compare.analysis import gsa
from compare import store
from compare.reports import figures as figures_
from firetruck_core.files import save_figure, write_text
from compare.reports.figures import DPI
from firetruck_core.jsonio import jsonable, text_infinity
from compare.reports.markdown import number, table as _table
from compare.reports.oat import REPORT_JSON, REPORT_MD, output_line, runs_line, uncertain_note
from compare.reports.oat import build as build_oat

FIGURE = {"morris": "morris.png", "sobol": "sobol.png"}
OAT_SUBDIR = "oat"
MARKERS = ("o", "s")
TOP_S2 = 5  # the strongest pair interactions listed


def is_global(provenance: dict) -> bool:
    return "design" in provenance


def find_oat(directory, oat=None) -> Path | None:
    """The OAT store to set beside the global one: `oat`, or DIR/oat if it is a store."""
    if oat is not None:
        return Path(oat)
    candidate = Path(directory) / OAT_SUBDIR
    return candidate if (candidate / store.PROVENANCE).exists() else None


def build(directory, oat=None, output: str = "rms") -> dict:
    """Everything the report says of the global store at `directory`, of `output` (one of
    the store's outputs: the spec's RMS by default); an OAT store beside it is read for the
    same output."""
    in_progress = store.writer(directory)  # before reading: a snapshot of a running study
    provenance = store.read_provenance(directory)
    if not is_global(provenance):
        raise store.StoreError(f"{directory} holds an OAT sweep: read it with "
                               "compare.StudyResult or python -m compare report")
    table = store.table_of(provenance)
    column = table.column(output)
    rows = store.read_rows(directory, provenance)
    method = provenance["design"]["method"]
    models = provenance["plan"]["models"]
    results = gsa.analyze(provenance, rows, column)
    # every model against the first, the reference ("agreement": the first of them)
    agreements = [gsa.agreement(results[models[0]]["indices"], results[m]["indices"], method,
                                (models[0], m)) for m in models[1:]]
    agreement = agreements[0] if agreements else None
    oat_dir, versus = find_oat(directory, oat), None
    if oat_dir is not None:
        try:
            oat_report = build_oat(oat_dir, output)
        except store.StoreError as exc:  # say which of the two stores it is about
            raise store.StoreError(f"the OAT store {oat_dir}: {exc}") from None
        oat_prov = oat_report["provenance"]
        within = gsa.oat_within(oat_prov, oat_report["rows"],
                                dict(zip(provenance["design"]["params"],
                                         map(tuple, provenance["design"]["bounds"]))),
                                store.table_of(oat_prov).column(output))
        versus = {"directory": str(oat_dir),
                  "same_base": oat_prov["parameter_set"]["values"]
                  == provenance["parameter_set"]["values"],
                  "levels": [oat_prov["plan"]["levels"][i] for i in (0, -1)],
                  "models": {m: {"whole": gsa.versus_oat(results[m]["indices"],
                                                         oat_report["results"][m], method),
                                 "within": gsa.versus_oat(results[m]["indices"], within[m],
                                                          method)}
                             for m in models if m in oat_report["results"]}}
    return {"directory": str(directory), "provenance": provenance, "rows": rows,
            "output": output, "outputs": table.outputs, "trucks": table.trucks,
            "method": method, "results": results, "agreement": agreement,
            "agreements": agreements, "oat": versus,
            "in_progress": in_progress}


def to_json(report: dict) -> dict:
    """The `report --json` object of a global store."""
    results = report["results"]
    out = {
        "method": report["method"],
        "output": report["output"],
        "design": report["provenance"]["design"],
        "models": {m: r["indices"] for m, r in results.items()},
        "runs": {m: {k: r[k] for k in ("groups", "complete", "failed", "uncertain", "missing")}
                 for m, r in results.items()},
        "ranking": {m: gsa.ranking(r["indices"], report["method"]) if r["indices"] else None
                    for m, r in results.items()},
        "agreement": report["agreement"],
        "agreements": report["agreements"],
        "oat": report["oat"],
        "in_progress": report["in_progress"],
    }
    if report["method"] == "sobol":
        out["S2"] = {m: r["S2"] for m, r in results.items()}
    return jsonable(out, text_infinity)


# --- Markdown ---------------------------------------------------------------------------

def _g(x, digits=3) -> str:
    return number(x, digits)


def _pm(x, conf) -> str:
    return f"{_g(x)} ± {_g(conf, 2)}"


# What a study's runs come in: (one, many); one failed run costs its whole group.
GROUP = {"morris": ("trajectory", "trajectories"),
         "sobol": ("block", "base samples (blocks of 2D + 2 runs)")}


def _design_line(record: dict) -> str:
    d = len(record["params"])
    if record["method"] == "morris":
        return (f"Morris (SALib), r = {record['trajectories']} trajectories on a "
                f"{record['num_levels']}-level grid, seed {record['seed']}: "
                f"r (D + 1) = {record['trajectories'] * (d + 1)} runs per model")
    return (f"Sobol' (SALib: Saltelli's scheme on a scrambled Sobol' sequence), "
            f"N = {record['samples']}, seed {record['seed']}: N (2D + 2) = "
            f"{record['samples'] * (2 * d + 2)} runs per model")


METHOD_NAME = {"morris": "Morris", "sobol": "Sobol'"}


def _design_title(record: dict) -> str:
    size = (f"r = {record['trajectories']}" if record["method"] == "morris"
            else f"N = {record['samples']}")
    return f"{METHOD_NAME[record['method']]} (SALib), {size}, seed {record['seed']}"


EXPLAIN = {
    "morris": ("mu* (mu_star) is the mean absolute elementary effect: the output's change "
               "when the parameter steps by 2/3 of its range (the 4-level grid), divided by "
               "2/3, i.e. per full range (for a linear model exactly slope x (high - low)), "
               "averaged over the trajectories, in the output's unit; ± is its 95 % bootstrap "
               "interval. sigma, the spread of the effects, is large against mu* where the "
               "effect depends on where the other parameters are (nonlinearity or "
               "interaction), which one-at-a-time cannot show; sigma/mu* > 1 is commonly read "
               "as strongly nonlinear or interacting."),
    "sobol": ("S1 is the share of the output's variance that the parameter causes alone; "
              "ST (total) the share it takes part in, its interactions included; ± are 95 % "
              "bootstrap intervals. ST - S1 is what the parameter does only together with "
              "others: invisible to a one-at-a-time study. Parameters with ST near 0 can be "
              "fixed anywhere in their range."),
}


def _model_section(m: str, result: dict, record: dict, method: str) -> list[str]:
    kin = record["plan"]["kinematics"].get(m)
    lines = ["", f"## {m}" + (f" ({kin} kinematics)" if kin else ""), "",
             f"Complete {GROUP[method][1]}: {result['complete']} of {result['groups']}"
             f" ({result['failed']} failed runs, {result['missing']} missing; a "
             f"{GROUP[method][0]} with one of them is left out)."
             + (f" {result['uncertain']} uncertain runs (the accuracy check did not reach the "
                "accuracy asked for) are used with their values."
                if result["uncertain"] else "")]
    if result["indices"] is None:
        why = (f"the output is constant ({result['constant']:g})" if "constant" in result
               else "fewer than two complete groups")
        return lines + ["", f"No indices: {why}."]
    order = gsa.ranking(result["indices"], method)
    bounds = dict(zip(record["design"]["params"], record["design"]["bounds"]))
    rows = []
    for rank, p in enumerate(order, 1):
        r, (low, high) = result["indices"][p], bounds[p]
        if method == "morris":
            rows.append([rank, f"`{p}`", _g(low, 4), _g(high, 4), _pm(r["mu_star"],
                         r["mu_star_conf"]), _g(r["sigma"]), _g(r["mu"])])
        else:
            rows.append([rank, f"`{p}`", _g(low, 4), _g(high, 4), _pm(r["S1"], r["S1_conf"]),
                         _pm(r["ST"], r["ST_conf"]), _g(r["ST"] - r["S1"], 2)])
    header = (["rank", "param", "low", "high", "mu* ± 95 %", "sigma", "mu"] if method == "morris"
              else ["rank", "param", "low", "high", "S1 ± 95 %", "ST ± 95 %", "ST - S1"])
    lines += [""] + _table(header, rows)
    if method == "sobol" and result["S2"]:
        top = sorted(result["S2"].items(), key=lambda kv: -kv[1]["S2"])[:TOP_S2]
        lines += ["", "Strongest pair interactions (second-order S2):", ""]
        lines += _table(["pair", "S2 ± 95 %"],
                        [[f"`{k.replace(',', '` × `')}`", _pm(v["S2"], v["S2_conf"])]
                         for k, v in top])
    return lines


def agreement_section(agr: dict, method: str) -> list[str]:
    """The section on one model's indices against the reference's."""
    a, b = agr["models"]
    keys = ("mu_star",) if method == "morris" else ("S1", "ST")
    n = len(agr["params"])
    lines = ["", f"## Agreement: {b} against {a}", "",
             f"Rankings by {agr['index']}: Spearman rho {_g(agr['spearman'])}, Kendall tau "
             f"{_g(agr['kendall'])}; same most influential parameter: "
             f"{'yes' if agr['same_top'] else '**no**'}. "
             + "; ".join(f"{k} within the combined 95 % intervals for "
                         f"{agr['within_conf'][k]} of {n} parameters (largest difference "
                         f"{_g(agr['max_abs_diff'][k])})" for k in keys) + ".", ""]
    rows = []
    for p in agr["ranking"][0]:
        r = agr["params"][p]
        rows.append([f"`{p}`", f"{r['rank'][0]} / {r['rank'][1]}"]
                    + [f"{_g(r[k][0])} / {_g(r[k][1])} ({'ok' if r[f'{k}_within_conf'] else '**out**'})"
                       for k in keys])
    return lines + _table(["param", f"rank ({a} / {b})"] + [f"{k} ({a} / {b})" for k in keys],
                          rows)


def _oat_section(versus: dict, method: str) -> list[str]:
    lines = ["", f"## The global ranking beside the OAT fuzzy ranking ({versus['directory']})",
             "", f"The OAT store's levels run from {versus['levels'][0]} to "
             f"{versus['levels'][1]} % of the base value, one parameter at a time; its ranking "
             "orders by membership in set 4, then 3, then 2, then SI worst, over its whole "
             "range and over the levels within this study's bounds only. A parameter is "
             "marked where one ranking puts it in the top half and the other in the bottom "
             "half."]
    if not versus["same_base"]:
        lines.append("**The OAT store has another base parameter set than this study.**")
    for m, both in versus["models"].items():
        whole, within = both["whole"], both["within"]
        if whole is None:
            lines += ["", f"{m}: no parameters in common with indices and memberships."]
            continue
        for label, v in (("whole OAT range", whole), ("OAT within the bounds", within)):
            if v is not None:
                lines += ["", f"{m}, {label}: {len(v['params_compared'])} parameters; "
                          f"Spearman rho {_g(v['spearman'])}, Kendall tau {_g(v['kendall'])}; "
                          "they disagree on "
                          + (", ".join(f"`{p}`" for p in v["disagree"]) or "none") + "."]
        rows = []
        for p in whole["global"]:
            w, i = whole["params"][p], (within or {"params": {}})["params"].get(p)
            rows.append([f"`{p}`", w["global_rank"], w["oat_rank"],
                         "**disagree**" if w["disagree"] else "",
                         i["oat_rank"] if i else "–",
                         "**disagree**" if i and i["disagree"] else ""])
        lines += [""] + _table(["param", f"global rank ({gsa.MAIN_INDEX[method]})",
                                "OAT rank (whole)", "", "OAT rank (within bounds)", ""], rows)
    return lines


def markdown(report: dict) -> str:
    prov, method = report["provenance"], report["method"]
    pset = prov["parameter_set"]
    lines = [
        f"# Global sensitivity report: {report['directory']}", "",
        f"- Design: {_design_line(prov['design'])}",
        "- Models: " + ", ".join(prov["plan"]["models"]),
        f"- Parameter set: {pset['name']}" + (f" ({pset['citation']})" if pset["citation"]
                                               else ""),
        f"- Parameters varied: {len(prov['design']['params'])}, each uniformly between its "
        "low and high bound; the others at their base value",
        f"- Runs: {runs_line(report['rows'])}",
        f"- Created {prov['created']}, git revision {prov['git_revision'] or 'unknown'}",
        output_line(report["output"], report["outputs"], report["trucks"]),
    ]
    if report["in_progress"] is not None:
        lines.append(f"- **In progress**: a study is writing into this store "
                     f"({store.describe_holder(report['in_progress'])}); this report is a "
                     "snapshot of the runs saved so far")
    lines += ["", EXPLAIN[method]]
    for m, result in report["results"].items():
        lines += _model_section(m, result, prov, method)
    for agr in report["agreements"]:
        lines += agreement_section(agr, method)
    if report["oat"]:
        lines += _oat_section(report["oat"], method)
    lines += ["", "## Figure", "", f"![indices]({FIGURE[method]})"]
    return "\n".join(lines) + "\n"


# --- Figure -----------------------------------------------------------------------------

def figure(report: dict):
    """The mu*-sigma plane (Morris) or S1 and ST bars (Sobol'), models overlaid (a Figure)."""
    figures_.configure()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    method, results = report["method"], report["results"]
    params = report["provenance"]["design"]["params"]
    fig = Figure(figsize=(7.5, 5.0) if method == "morris" else (max(6.0, 0.45 * len(params)
                                                                     * len(results)), 4.5),
                 layout="constrained")
    FigureCanvasAgg(fig)  # Agg, whatever pyplot's backend is
    ax = fig.subplots()
    if method == "morris":
        top = 0.0
        for (m, r), marker in zip(results.items(), MARKERS):
            if r["indices"] is None:
                continue
            x = [r["indices"][p]["mu_star"] for p in params]
            y = [r["indices"][p]["sigma"] for p in params]
            xerr = [r["indices"][p]["mu_star_conf"] for p in params]
            ax.errorbar(x, y, xerr=xerr, fmt=marker, ms=5, lw=0.8, capsize=2, label=m,
                        mfc="none" if marker == "s" else None)
            for p, xi, yi in zip(params, x, y):
                ax.annotate(p, (xi, yi), fontsize=7, xytext=(3, 3), textcoords="offset points")
            top = max(top, max(x), max(y))
        for ratio in (0.1, 0.5, 1.0):  # sigma / mu*: linear, monotonic, non-monotonic
            ax.plot([0, top * 1.05], [0, ratio * top * 1.05], ls=":", color="grey", lw=0.8)
            ax.annotate(f"σ/μ* = {ratio:g}", (top * 1.05, ratio * top * 1.05), fontsize=7,
                        color="grey")
        ax.set_xlabel("μ* (mean |elementary effect|), ± 95 %")
        ax.set_ylabel("σ (spread of the elementary effects)")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
    else:
        import numpy as np

        x = np.arange(len(params))
        width = 0.8 / (2 * max(1, len(results)))
        k = 0
        for m, r in results.items():
            if r["indices"] is None:
                continue
            for index, hatch in (("S1", ""), ("ST", "//")):
                ax.bar(x + (k - len(results) + 0.5) * width,
                       [r["indices"][p][index] for p in params], width,
                       yerr=[r["indices"][p][f"{index}_conf"] for p in params], capsize=2,
                       hatch=hatch, label=f"{m} {index}", alpha=0.8)
                k += 1
        ax.set_xticks(x, params, rotation=60, fontsize=8)
        ax.set_ylabel("Sobol' index (± 95 %)")
        ax.axhline(0, color="black", lw=0.6)
    figures_.legend(ax, fontsize=8)
    ax.set_title(f"{_design_title(report['provenance']['design'])}; output {report['output']}",
                 fontsize=9)
    return fig


def write(directory, oat=None, output: str = "rms") -> tuple[dict, str]:
    """Build the report of the global store at `directory` (of `output`) and write its files
    there."""
    report = build(directory, oat, output)
    text = markdown(report)
    directory = Path(directory)
    write_text(directory / REPORT_MD, text)
    write_text(directory / REPORT_JSON,
                       json.dumps(to_json(report), indent=1, allow_nan=False) + "\n")
    save_figure(figure(report), directory / FIGURE[report["method"]], dpi=DPI, close=False)
    return report, text



def summary_line(report: dict, command: str) -> str:
    """A global study's summary in one line: each model's parameters by the main index
    (the three first), and the command for the whole report."""
    method = report["method"]
    index = gsa.MAIN_INDEX[method]
    ranked = {m: gsa.ranking(r["indices"], method) if r["indices"] else None
              for m, r in report["results"].items()}
    return (f"most influential by {index} of {report['output']}: "
            + "; ".join(f"{m} {', '.join(order[:3])}" if order else f"{m} no indices"
                        for m, order in ranked.items())
            + uncertain_note(report["results"])
            + f"; indices, agreement and figures: {command}")
