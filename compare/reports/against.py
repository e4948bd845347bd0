"""Two stores of the same plan compared as one: `report DIR --against OTHER`.

A verification run often sweeps each model into a store of its own (on different
machines, at different times, or a model added later). Two stores hold the same plan
when they vary the same parameters over the same levels (OAT) or the same design
(global: method, parameters, bounds, size, seed) from the same base point; then every
model of OTHER is compared with the first model of DIR, the reference, exactly as the
models of one store are: per step for OAT, index by index for a global design.
"""

from __future__ import annotations

import dataclasses

from firetruck_core import Scenario

from compare import store
from compare.analysis import gsa
from compare.analysis.agreement import agreement
from compare.reports import gsa as gsa_report
from compare.reports import oat
from compare.reports.markdown import fraction, number
from firetruck_core.jsonio import jsonable, text_infinity


def plan_difference(a: dict, b: dict) -> str | None:
    """The first difference between the plans of two store records, in words; None if the
    same plan (the models and their settings may differ: they are what is compared).

    Parameters
    ----------
    a, b : dict
        Two stores' provenance records.

    Returns
    -------
    str or None

    Example
    -------
    >>> plan = {"plan": {"params": ["m"], "levels": [50, 100]},
    ...         "parameter_set": {"values": {"m": 1.0}}}
    >>> plan_difference(plan, plan) is None
    True
    """
    kinds = [("an OAT sweep", "a global study")[store.is_global(r)] for r in (a, b)]
    if kinds[0] != kinds[1]:
        return f"one holds {kinds[0]}, the other {kinds[1]}"
    if store.is_global(a):
        for key in sorted(set(a["design"]) | set(b["design"])):
            if a["design"].get(key) != b["design"].get(key):
                return (f"design {key}: {a['design'].get(key)!r} against "
                        f"{b['design'].get(key)!r}")
    for key in ("params", "levels"):
        if a["plan"].get(key) != b["plan"].get(key):
            return f"plan {key}: {a['plan'].get(key)!r} against {b['plan'].get(key)!r}"
    va, vb = a["parameter_set"]["values"], b["parameter_set"]["values"]
    for name in list(va) + [n for n in vb if n not in va]:
        if va.get(name) != vb.get(name):
            return f"base point: {name} = {va.get(name)!r} against {vb.get(name)!r}"
    return None


# The settings that say what is simulated (not how it is solved): a difference in one of
# them makes two stores answer different questions, which the comparison names.
SIMULATED = tuple(f.name for f in dataclasses.fields(Scenario)) + ("kinematics", "grid")


def settings_differences(a: dict, b: dict, ref: str, models_b: list) -> list[str]:
    """Each setting of what is simulated (road, gravity, kinematics, ...) in which a model
    of the store `b` differs from the reference of `a`, in words.

    Parameters
    ----------
    a, b : dict
        The two stores' provenance records.
    ref : str
        The reference model of `a`.
    models_b : list of str
        The models of `b`.

    Returns
    -------
    list of str

    Example
    -------
    >>> settings_differences({"settings": {"x": {"gravity": False}}},
    ...                      {"settings": {"y": {"gravity": True}}}, "x", ["y"])
    ['gravity: False (x) against True (y)']
    """
    mine = (a.get("settings") or {}).get(ref) or {}
    out = []
    for m in models_b:
        theirs = (b.get("settings") or {}).get(m) or {}
        for key in SIMULATED:
            if key in mine and key in theirs and mine[key] != theirs[key]:
                out.append(f"{key}: {mine[key]!r} ({ref}) against {theirs[key]!r} ({m})")
    return out


def run_lines(report: dict, directory, is_global: bool) -> list[str]:
    """Per model of a store: its failed and missing runs (nothing when every run is there
    and ok), e.g. "mbs in OTHER: 11 of 78 runs failed"."""
    out = []
    for m, runs in report["runs"].items():
        total = sum(runs.get(k, 0) for k in ("ok", "uncertain", "failed", "missing")) \
            if not is_global else None
        for what in ("failed", "missing"):
            n = runs.get(what) or 0
            if n:
                of = f" of {total}" if total else ""
                out.append(f"{m} in {directory}: {n}{of} runs {what}")
    return out


def _flagged(agr: dict, is_global: bool) -> bool:
    """A pair the comparison flags: an OAT output difference that can move an SI across a
    set threshold, or a global main index outside the two runs' combined 95 % intervals."""
    if not is_global:
        return bool(agr.get("flagged"))
    main = agr["index"]
    return agr["within_conf"].get(main, len(agr["params"])) < len(agr["params"])


def _labels(models_a, models_b, directory, other) -> list[tuple[str, str]]:
    """(reference label, label) per model of OTHER; a name in both stores gets its store."""
    ref = models_a[0]
    same = ref in models_b
    ref_label = f"{ref} ({directory})" if same else ref
    return [(ref_label, f"{m} ({other})" if m in models_a else m) for m in models_b]


def build(directory, other, output: str | None = None) -> dict:
    """The agreement of every model of the store `other` with the reference (the first
    model) of the store `directory`.

    Parameters
    ----------
    directory, other : str or Path
        Two stores of the same plan.
    output : str
        The output compared (one both stores hold).

    Returns
    -------
    dict
        ``global``, ``directory``, ``against``, ``output``, ``agreements`` (one per model of
        `other`, with the keys of a store's own agreement) and ``agreement`` (the first).

    Raises
    ------
    compare.store.StoreError
        A store cannot be read, or the two hold different plans (naming the first
        difference).

    Example
    -------
    >>> build("results/ode", "results/mbs")["agreement"]["max_rms_rel_diff"]  # doctest: +SKIP
    """
    a, b = store.read_provenance(directory), store.read_provenance(other)
    diff = plan_difference(a, b)
    if diff:
        raise store.StoreError(f"{directory} and {other} hold different plans ({diff}): only "
                               "stores of the same plan compare")
    is_global = store.is_global(a)
    warnings = [f"{d} is being written now ({store.describe_holder(holder)}): this compares "
                "the runs on disk so far" for d in (directory, other)
                if (holder := store.writer(d)) is not None]
    rep_a = gsa_report.build(directory, None, output) if is_global else oat.build(directory, output)
    rep_b = gsa_report.build(other, None, output) if is_global else oat.build(other, output)
    ref = a["plan"]["models"][0]
    agreements = []
    for m, labels in zip(b["plan"]["models"],
                         _labels(a["plan"]["models"], b["plan"]["models"], directory, other)):
        if is_global:
            agreements.append(gsa.agreement(rep_a["results"][ref]["indices"],
                                            rep_b["results"][m]["indices"], a["design"]["method"],
                                            labels))
        else:
            agreements.append(agreement(rep_a["results"][ref], rep_b["results"][m], labels))
    for agr in agreements:
        agr["flagged"] = _flagged(agr, is_global)
    return {"global": is_global, "directory": str(directory), "against": str(other),
            "output": output, "method": a["design"]["method"] if is_global else "oat",
            "agreements": agreements, "agreement": agreements[0],
            "flagged": any(agr["flagged"] for agr in agreements),
            "settings_differ": settings_differences(a, b, ref, b["plan"]["models"]),
            "runs": run_lines(rep_a, directory, is_global) + run_lines(rep_b, other, is_global),
            "warnings": warnings}


def to_json(report: dict) -> dict:
    """The `report DIR --against OTHER --json` object."""
    return jsonable({k: report[k] for k in ("directory", "against", "output", "method",
                                            "flagged", "agreement", "agreements",
                                            "settings_differ", "runs", "warnings")},
                    text_infinity)


def markdown(report: dict) -> str:
    """The comparison as markdown: one agreement section per model of OTHER."""
    lines = [f"# {report['against']} against {report['directory']}", "",
             f"- Output compared: `{report['output']}`; the reference is the first model of "
             f"{report['directory']}"]
    lines += [f"- **Warning**: {w}" for w in report["warnings"]]
    lines += [f"- **Settings differ**: {d}" for d in report["settings_differ"]]
    lines += [f"- Runs: {r}" for r in report["runs"]]
    for agr in report["agreements"]:
        if report["global"]:
            lines += gsa_report.agreement_section(agr, report["method"])
            continue
        a, b = agr["models"]
        lines += ["", f"## Agreement: {b} against {a}", "",
                  f"Steps in the same fuzzy set: {fraction(agr['same_set_fraction'])} of "
                  f"{agr['steps_compared']}; largest relative difference "
                  f"{number(agr['max_rms_rel_diff'], 3)} (at `{agr['worst_output_param']}`); "
                  "worst parameter (largest membership difference): "
                  f"`{agr['worst_param']}`." + oat.flag_line(agr), ""]
        lines += oat.agreement_table(agr, report["output"])
    return "\n".join(lines) + "\n"
