"""The report of a global store (Morris, Sobol', eFAST, delta, PAWN): indices, convergence,
warnings, agreement, OAT beside, figures.

`build(directory, oat=None)` reads the store and computes everything (a plain
dict); `to_json`, `markdown` and the figures present it; `write(directory)` writes
report.md, report.json and the figures into the store (for an output other than the store's
default: report-OUTPUT.md, report-OUTPUT.json, NAME-OUTPUT.png): the method's own (morris.png:
the mu*-sigma plane; sobol.png, fast.png: S1 and ST bars; delta.png: delta and S1
bars; pawn.png: the median KS distance with its range over the slices),
convergence.png (the indices against the number of samples they are computed from)
and, for Sobol', s2.png (the second-order indices as a heatmap).

Every figure function (`plot_indices`, `plot_convergence`, `plot_s2`) draws on the
caller's matplotlib Axes (`ax=`, a new Figure's when None) and returns it; `figure`,
`convergence_figure` and `s2_figure` make the Figures that `write` saves.

The OAT fuzzy ranking is set beside the global one when an OAT store of the same
model is given (`oat`) or sits in the subdirectory `oat` of the global store.
"""

from __future__ import annotations

import json
from pathlib import Path

from compare.analysis import gsa

from compare.analysis import methods
from compare import store
from compare.reports.gsa_figures import (convergence_figure, figure, has_convergence, has_s2,
                                         s2_figure)
from firetruck_core.files import save_figure, write_text
from compare.reports.figures import DPI
from firetruck_core.jsonio import jsonable, text_infinity
from compare.reports.markdown import number, table as _table
from compare.reports.oat import REPORT_JSON, REPORT_MD, output_line, runs_line, uncertain_note
from compare.reports.outputs import report_file
from compare.reports.oat import build as build_oat
from compare.reports.outputs import describe, rename_keys

FIGURE = {m: f"{m}.png" for m in methods.METHODS}
CONVERGENCE_PNG, S2_PNG = "convergence.png", "s2.png"
OAT_SUBDIR = "oat"
TOP_S2 = 5  # the strongest pair interactions listed
SUMMARY_WARNINGS = 3  # the warnings the one-line summary names


def find_oat(directory, oat=None) -> Path | None:
    """The OAT store to set beside the global one: `oat`, or DIR/oat if it is a store."""
    if oat is not None:
        return Path(oat)
    candidate = Path(directory) / OAT_SUBDIR
    return candidate if (candidate / store.PROVENANCE).exists() else None


def build(directory, oat=None, output: str | None = None) -> dict:
    """Everything the report says of the global store at `directory`, of `output` (one of
    the store's outputs: the spec's RMS by default); an OAT store beside it is read for the
    same output."""
    in_progress = store.writer(directory)  # before reading: a snapshot of a running study
    provenance = store.read_provenance(directory)
    if not store.is_global(provenance):
        raise store.StoreError(f"{directory} holds an OAT sweep: read it with "
                               "compare.StudyResult or python -m compare report")
    table = store.table_of(provenance)
    column = table.column(output)
    output = output or table.outputs[0]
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
    design = methods.from_record(provenance["design"])
    report = {"directory": str(directory), "provenance": provenance, "rows": rows,
              "output": output, "outputs": table.outputs, "trucks": table.trucks,
              "method": method, "results": results, "agreement": agreement,
              "agreements": agreements, "oat": versus,
              "in_progress": in_progress,
              "groups": design.problem.members if design.problem.groups else None,
              "warnings": gsa.warnings(method, results)}
    report["described"] = describe(provenance, output, table.trucks)
    report["unit"] = report["described"]["unit"] or None
    return report


def _convergence_json(conv: dict | None, factor: str) -> dict | None:
    if conv is None:
        return None
    return {"sizes": conv["sizes"], **conv["indices"][factor],
            "settled": conv["settled"][factor]}


def to_json(report: dict) -> dict:
    """The `report --json` object of a global store."""
    results = report["results"]
    out = {
        "method": report["method"],
        "output": report["output"],
        "output_unit": report["described"]["unit"],
        "design": report["provenance"]["design"],
        "models": {m: None if r["indices"] is None else
                   {p: {**x, "convergence": _convergence_json(r["convergence"], p)}
                    for p, x in r["indices"].items()}
                   for m, r in results.items()},
        "runs": {m: {k: r[k] for k in ("groups", "complete", "failed", "uncertain", "missing")}
                 for m, r in results.items()},
        "ranking": {m: gsa.ranking(r["indices"], report["method"]) if r["indices"] else None
                    for m, r in results.items()},
        "agreement": report["agreement"],
        "agreements": report["agreements"],
        "oat": report["oat"],
        "in_progress": report["in_progress"],
        "groups": report["groups"],
        "convergence": {m: _convergence_summary(r["convergence"])
                        for m, r in results.items()},
        "warnings": report["warnings"],
    }
    if report["method"] == "sobol":
        out["S2"] = {m: r["S2"] for m, r in results.items()}
    return rename_keys(jsonable(out, text_infinity), report["output"])


def _convergence_summary(conv: dict | None) -> dict | None:
    """Per model: the sizes, their unit, and which factors have not settled (per index)."""
    if conv is None:
        return None
    indices = list(next(iter(conv["settled"].values()), {}))
    not_settled = {i: [f for f, s in conv["settled"].items() if s[i] is False]
                   for i in indices}
    unknown = {i: [f for f, s in conv["settled"].items() if s[i] is None] for i in indices}
    return {"sizes": conv["sizes"], "unit": conv["unit"], "not_settled": not_settled,
            "settled": all(not v for v in not_settled.values())
            and all(not v for v in unknown.values())}


# --- Markdown ---------------------------------------------------------------------------

def _g(x, digits=3) -> str:
    return number(x, digits)  # three digits in the global report


def _pm(x, conf) -> str:
    return f"{_g(x)} ± {_g(conf, 2)}"


# What a study's runs come in: (one, many); one failed run costs its whole group.
GROUP = {"morris": ("trajectory", "trajectories"),
         "sobol": ("block", "base samples (blocks of 2D + 2 runs)"),
         "fast": ("curve", "search curves (one per parameter, N runs each)"),
         "delta": ("run", "runs"),
         "pawn": ("run", "runs")}
METHOD_NAME = methods.METHOD_NAMES


def _factors(record: dict) -> tuple[int, str]:
    """(G, "G") for a grouped design, (D, "D") otherwise."""
    groups = record.get("groups")
    return (len(dict.fromkeys(groups)), "G") if groups else (len(record["params"]), "D")


def _design_line(record: dict) -> str:
    d = len(record["params"])
    g, f = _factors(record)
    grouped = (f" in {g} groups" if record.get("groups") else "")
    method = record["method"]
    if method == "morris":
        return (f"Morris (SALib), r = {record['trajectories']} trajectories on a "
                f"{record['num_levels']}-level grid, seed {record['seed']}: "
                f"r ({f} + 1) = {record['trajectories'] * (g + 1)} runs per model{grouped}")
    if method == "sobol":
        return (f"Sobol' (SALib: Saltelli's scheme on a scrambled Sobol' sequence), "
                f"N = {record['samples']}, seed {record['seed']}: N (2{f} + 2) = "
                f"{record['samples'] * (2 * g + 2)} runs per model{grouped}")
    if method == "fast":
        return (f"eFAST (SALib, M = {record['M']} harmonics), N = {record['samples']} points "
                f"per search curve, seed {record['seed']}: N D = {record['samples'] * d} "
                "runs per model")
    return (f"{METHOD_NAME[method]} (SALib) on a Latin hypercube of N = {record['samples']} "
            f"samples, seed {record['seed']}: N = {record['samples']} runs per model"
            + (f"; {record['slices']} conditioning slices" if method == "pawn" else ""))


EXPLAIN = {
    "morris": ("mu* (mu_star) is the mean absolute elementary effect: the output's change "
               "when the parameter steps by 2/3 of its range (the 4-level grid), divided by "
               "2/3, i.e. per full range (for a linear model exactly slope x (high - low)), "
               "averaged over the trajectories, in the output's unit; ± is its 95 % bootstrap "
               "interval. sigma, the spread of the effects, is large against mu* where the "
               "effect depends on where the other parameters are (nonlinearity or "
               "interaction), which one-at-a-time cannot show; sigma/mu* > 1 is commonly read "
               "as strongly nonlinear or interacting. A group's members step together (each "
               "up or down), and SALib gives sigma for groups of one parameter only."),
    "sobol": ("S1 is the share of the output's variance that the parameter causes alone; "
              "ST (total) the share it takes part in, its interactions included; ± are 95 % "
              "bootstrap intervals. ST - S1 is what the parameter does only together with "
              "others: invisible to a one-at-a-time study. Parameters with ST near 0 can be "
              "fixed anywhere in their range."),
    "fast": ("eFAST estimates the same S1 and ST as Sobol' from the spectrum of the output "
             "along one search curve per parameter (the parameter at a high frequency, the "
             "others at low ones). ± are SALib's bootstrap intervals, which SALib itself "
             "calls indicative only: read them as a lower bound on the uncertainty."),
    "delta": ("delta (Borgonovo's moment-independent index) is half the expected L1 "
              "distance between the output's density and its density with the parameter "
              "fixed: 0 when fixing it changes nothing, 1 at most; it sees effects on the "
              "whole distribution, not only on the variance. S1 is the first-order Sobol' "
              "index from the same runs. ± are 95 % bootstrap intervals (SALib)."),
    "pawn": ("PAWN conditions the output's distribution on 10 slices of each parameter and "
             "takes the Kolmogorov-Smirnov distance of each conditional distribution from "
             "the unconditional one: the median (the index ranked), mean, minimum, maximum "
             "and CV over the slices. A parameter without influence still shows a distance "
             "of sampling noise, about 1.36 / sqrt(N / 10) at most at 95 %; ± are 95 % "
             "intervals from a bootstrap of SALib's estimator over the runs (SALib gives "
             "none)."),
}

# Per method: the columns of the index table, as (title, cell of a factor's indices).
COLUMNS = {
    "morris": [("mu* ± 95 %", lambda r: _pm(r["mu_star"], r["mu_star_conf"])),
               ("sigma", lambda r: _g(r["sigma"])), ("mu", lambda r: _g(r["mu"]))],
    "sobol": [("S1 ± 95 %", lambda r: _pm(r["S1"], r["S1_conf"])),
              ("ST ± 95 %", lambda r: _pm(r["ST"], r["ST_conf"])),
              ("ST - S1", lambda r: _g(r["ST"] - r["S1"], 2))],
    "delta": [("delta ± 95 %", lambda r: _pm(r["delta"], r["delta_conf"])),
              ("S1 ± 95 %", lambda r: _pm(r["S1"], r["S1_conf"]))],
    "pawn": [("median KS ± 95 %", lambda r: _pm(r["median"], r["median_conf"])),
             ("mean ± 95 %", lambda r: _pm(r["mean"], r["mean_conf"])),
             ("min", lambda r: _g(r["minimum"])), ("max", lambda r: _g(r["maximum"])),
             ("CV", lambda r: _g(r["CV"], 2))],
}
COLUMNS["fast"] = COLUMNS["sobol"]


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
               else "too few complete groups")
        return lines + ["", f"No indices: {why}."]
    order = gsa.ranking(result["indices"], method)
    design = methods.from_record(record["design"])
    members = design.problem.members
    bounds = dict(zip(record["design"]["params"], record["design"]["bounds"]))
    grouped = bool(design.problem.groups)
    rows = []
    for rank, p in enumerate(order, 1):
        r = result["indices"][p]
        where = ([", ".join(f"`{x}`" for x in members[p])] if grouped
                 else [_g(bounds[p][0], 4), _g(bounds[p][1], 4)])
        rows.append([rank, f"`{p}`", *where, *(cell(r) for _, cell in COLUMNS[method])])
    header = (["rank", "group", "parameters"] if grouped else ["rank", "param", "low", "high"])
    lines += [""] + _table(header + [t for t, _ in COLUMNS[method]], rows)
    if method == "sobol" and result["S2"]:
        top = sorted(result["S2"].items(), key=lambda kv: -kv[1]["S2"])[:TOP_S2]
        lines += ["", "Strongest pair interactions (second-order S2):", ""]
        lines += _table(["pair", "S2 ± 95 %"],
                        [[f"`{k.replace(',', '` × `')}`", _pm(v["S2"], v["S2_conf"])]
                         for k, v in top])
    return lines + _convergence_section(result, design, order)


def _convergence_section(result: dict, design, order: list[str]) -> list[str]:
    conv = result["convergence"]
    if conv is None:
        return ["", "Convergence: not available for eFAST (each index needs its parameter's "
                "whole search curve of N runs, so no subset of the runs is a design); compare "
                "with a study at another N."]
    sizes, unit = conv["sizes"], conv["unit"]
    lines = ["", f"Convergence: the indices recomputed on the first "
             f"{', '.join(map(str, sizes))} {unit} of the runs already made (no new runs); "
             "an index has settled when every estimate from half the size on lies within "
             "the final 95 % interval and each change between those subsets within both "
             "subsets' intervals."]
    complete = conv.get("complete") or sizes
    if list(complete) != list(sizes):
        lines += ["", "Groups with a failed or missing run are left out of each subset: the "
                  f"columns come from {', '.join(map(str, complete))} complete "
                  f"{unit.split(' (')[0]}; a column with as many as the one before it "
                  "repeats its values."]
    for index in design.CONVERGENCE:
        conf = design.INTERVALS[index]
        loose = [f for f in order if conv["settled"][f][index] is False]
        lines += ["", f"{index}: settled for {len(order) - len(loose)} of {len(order)}"
                  + (f"; not settled: {', '.join(f'`{f}`' for f in loose)}" if loose else "")
                  + ".", ""]
        rows = []
        for f in order:
            s = conv["indices"][f]
            cells = [_g(x) if c is None else _pm(x, c) for x, c in zip(s[index], s[conf])]
            settled = conv["settled"][f][index]
            rows.append([f"`{f}`", *cells, {True: "yes", False: "**no**", None: "–"}[settled]])
        lines += _table(["", *(f"{n} {unit.split(' (')[0]}" + ("" if c == n else f" ({c} complete)")
                               for n, c in zip(sizes, complete)), "settled"], rows)
    return lines


def agreement_section(agr: dict, method: str) -> list[str]:
    """The section on one model's indices against the reference's."""
    a, b = agr["models"]
    keys = gsa.AGREE[method]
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


def figure_names(report: dict) -> list[str]:
    """The figures `write` saves for this report (the method's, convergence, S2), named for
    the store's default output; NAME-OUTPUT.png for another (`outputs.report_file`)."""
    names = ([FIGURE[report["method"]]] + ([CONVERGENCE_PNG] if has_convergence(report) else [])
             + ([S2_PNG] if has_s2(report) else []))
    return [report_file(n, report) for n in names]


def report_files(report: dict) -> list[str]:
    """The files `write` writes: report.md, report.json (report-OUTPUT.md, .json for an
    output other than the store's default) and the figures."""
    return [report_file(REPORT_MD, report), report_file(REPORT_JSON, report),
            *figure_names(report)]


def markdown(report: dict) -> str:
    prov, method = report["provenance"], report["method"]
    pset = prov["parameter_set"]
    lines = [
        f"# compare: global sensitivity report of {report['directory']}", "",
        f"- Design: {_design_line(prov['design'])}",
        "- Models: " + ", ".join(prov["plan"]["models"]),
        f"- Parameter set: {pset['name']}" + (f" ({pset['citation']})" if pset["citation"]
                                               else ""),
        f"- Parameters varied: {len(prov['design']['params'])}, each uniformly between its "
        "low and high bound; the others at their base value",
        f"- Runs: {runs_line(report['rows'])}",
        f"- Created {prov['created']}, git revision {prov['git_revision'] or 'unknown'}",
        output_line(report["described"], report["outputs"]),
    ]
    if report["groups"]:
        lines.append(f"- Groups ({len(report['groups'])}; each group's members move together, "
                     "and the indices are the groups'): "
                     + "; ".join(f"`{g}` = {', '.join(members)}"
                                 for g, members in report["groups"].items()))
    for g in prov.get("grown", []):
        lines.append(f"- Grown at {g['at']}: {g['key']} {g['from']} -> {g['to']}, the runs "
                     "already made kept")
    if report["in_progress"] is not None:
        lines.append(f"- **In progress**: a study is writing into this store "
                     f"({store.describe_holder(report['in_progress'])}); this report is a "
                     "snapshot of the runs saved so far")
    lines += ["", "## Warnings", ""]
    lines += ([f"- {w}" for w in report["warnings"]] if report["warnings"] else
              ["None: no index negative or above 1 beyond its interval, no ST below S1 beyond "
               "the intervals, no interval wider than its index, every index settled."])
    lines += ["", EXPLAIN[method]]
    for m, result in report["results"].items():
        lines += _model_section(m, result, prov, method)
    for agr in report["agreements"]:
        if agr is not None:
            lines += agreement_section(agr, method)
    if report["oat"]:
        lines += _oat_section(report["oat"], method)
    lines += ["", "## Figures", "", f"![indices]({report_file(FIGURE[method], report)})"]
    if has_convergence(report):
        lines += ["", f"![convergence]({report_file(CONVERGENCE_PNG, report)})"]
    if has_s2(report):
        lines += ["", f"![second-order indices]({report_file(S2_PNG, report)})"]
    return "\n".join(lines) + "\n"


def write(directory, oat=None, output: str | None = None) -> tuple[dict, str]:
    """Build the report of the global store at `directory` (of `output`) and write its files
    there."""
    report = build(directory, oat, output)
    text = markdown(report)
    directory = Path(directory)
    md, js, *pngs = report_files(report)
    write_text(directory / md, text)
    write_text(directory / js, json.dumps(to_json(report), indent=1, allow_nan=False) + "\n")
    makes = [figure] + [convergence_figure] * has_convergence(report) \
        + [s2_figure] * has_s2(report)
    for make, name in zip(makes, pngs):
        save_figure(make(report), directory / name, dpi=DPI, close=False)
    return report, text


def summary_line(report: dict, command: str) -> str:
    """A global study's summary in one line: each model's parameters by the main index
    (the three first), the warnings (the first few), and the command for the whole report."""
    method = report["method"]
    index = gsa.MAIN_INDEX[method]
    ranked = {m: gsa.ranking(r["indices"], method) if r["indices"] else None
              for m, r in report["results"].items()}
    warnings = report["warnings"]
    said = "; ".join(warnings[:SUMMARY_WARNINGS]) + (
        f"; and {len(warnings) - SUMMARY_WARNINGS} more" if len(warnings) > SUMMARY_WARNINGS
        else "")
    return (f"most influential by {index} of {report['output']}: "
            + "; ".join(f"{m} {', '.join(order[:3])}" if order else f"{m} no indices"
                        for m, order in ranked.items())
            + uncertain_note(report["results"])
            + (f"; {len(warnings)} warning{'s' * (len(warnings) > 1)}: {said}" if warnings
               else "; no warnings")
            + f"; indices, convergence, warnings and figures: {command}")
