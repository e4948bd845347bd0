"""A study's result read from its store: tables, indices, agreement, figures, reports.

`StudyResult` (an OAT store) and `GlobalResult` (a global design's) are what
`compare.OAT(...).run()` and `compare.Morris(...).run()` return and what
`compare.open_result(DIR)` reads; `write_report` writes a store's report files;
`compare_stores` compares two stores of the same plan.
"""

from __future__ import annotations

from pathlib import Path

from compare import store
from compare.analysis.sensitivity import SET_NAMES, SETS
from compare.reports import against
from compare.reports import gsa as gsa_report
from compare.reports import oat as report
from compare.reports import oat_figures
from compare.reports.global_result import GlobalResult
from compare.reports.result_base import StoreResult


class StudyResult(StoreResult):
    """A finished (or partial) OAT study read from its store.

    Parameters
    ----------
    directory : str or Path
        The store (`compare.OAT(...).run(DIR)`, `python -m compare sweep ... --out DIR`).
    output : str
        The output analysed (one the store holds: for the trucks one of
        firetruck_core.metrics.METRICS; default the spec's rms).
    sweep : compare.engine.sweep.SweepResult, optional
        What the run that made the result did (set by `.run`).

    Raises
    ------
    StoreError
        Not a store, a damaged one, a global store, or an output it does not hold.

    Example
    -------
    >>> result = StudyResult("results/quick")            # doctest: +SKIP
    >>> result.indices().loc["mbs"].sort_values("si_worst").tail(3)  # doctest: +SKIP
    """

    _global = False

    def _build(self, output: str) -> dict:
        return report.build(self.directory, output)

    def indices(self):
        """The sensitivity of every model and parameter.

        Returns
        -------
        pandas.DataFrame
            Indexed by (model, param): SI worst, the four set memberships, failed steps and
            steps.
        """
        import pandas as pd

        records = []
        for m, by_param in self.report["results"].items():
            for p, r in by_param.items():
                membership = r["membership"] or [None] * len(SETS)
                records.append({"model": m, "param": p, "si_worst": r["si_worst"],
                                **{SET_NAMES[k]: x for k, x in zip(SETS, membership)},
                                "failed_steps": r["failed"], "steps": r["steps"]})
        return pd.DataFrame(records).set_index(["model", "param"])

    def agreement(self):
        """The second model against the first, per parameter.

        Returns
        -------
        pandas.DataFrame or None
            Indexed by param: the largest relative output and SI differences, the largest
            membership difference, the dominant sets and whether they agree, the share of
            steps in the same set; None with one model (every model's against the first:
            ``self.report["agreements"]``).
        """
        import pandas as pd

        agr = self.report["agreement"]
        if agr is None:
            return None
        return pd.DataFrame([{"param": p, "max_rms_rel_diff": r["max_rms_rel_diff"],
                              "max_abs_si_diff": r["max_abs_si_diff"],
                              "max_membership_diff": r["max_membership_diff"],
                              "dominant_set": tuple(r["dominant"]),
                              "dominant_agrees": r["dominant_agrees"],
                              "same_set_fraction": r["same_set_fraction"]}
                             for p, r in agr["params"].items()]).set_index("param")

    def figures(self, *, percent: bool = False):
        """The report's figures, one panel per parameter.

        Parameters
        ----------
        percent : bool
            x in percent of the base value instead of the value in its unit.

        Returns
        -------
        tuple of matplotlib.figure.Figure
            (the output against parameter value, SI per step).
        """
        return (oat_figures.rms_figure(self.report, percent=percent),
                oat_figures.si_figure(self.report, percent=percent))

    def plot_rms(self, param: str, ax=None, *, percent: bool = False):
        """The output against one parameter, every model overlaid, the base value marked.

        Parameters
        ----------
        param : str
            A parameter of the study.
        ax : matplotlib.axes.Axes, optional
            Where to draw (a new figure if None).
        percent : bool
            x in percent of the base value.

        Returns
        -------
        matplotlib.axes.Axes
        """
        return oat_figures.rms_panel(self.report, param, ax, percent=percent)

    def plot_si(self, param: str, ax=None, *, percent: bool = False):
        """SI per step of one parameter, the set thresholds drawn.

        Parameters
        ----------
        param, ax, percent
            As for `plot_rms`.

        Returns
        -------
        matplotlib.axes.Axes
        """
        return oat_figures.si_panel(self.report, param, ax, percent=percent)

    def summary(self) -> str:
        """The study in one line.

        Returns
        -------
        str
            The most sensitive parameter of each model, and the command for the report.
        """
        return report.summary_line(self.report, self.report_command())

    def write_report(self) -> Path:
        """Write report.md, report.json and the figures into the store (report-OUTPUT.md
        ... for an output other than the store's default).

        Returns
        -------
        Path
            The markdown report's path.
        """
        rep, _ = report.write(self.directory, self.output)
        return self.directory / report.report_files(rep)[0]


def open_result(directory: str | Path, output: str | None = None,
                oat: str | Path | None = None) -> StudyResult | GlobalResult:
    """The result of the store at `directory`, whatever its design.

    Parameters
    ----------
    directory : str or Path
        A store (`OAT.run`, `Morris.run`, `python -m compare sweep|gsa`).
    output : str
        The output to analyse.
    oat : str or Path, optional
        A global store only: an OAT store whose ranking goes beside.

    Returns
    -------
    StudyResult or GlobalResult

    Raises
    ------
    StoreError
        Not a store, or a damaged one (one line naming the file).

    Example
    -------
    >>> open_result("results/quick").summary()   # doctest: +SKIP
    """
    if not str(directory).strip():
        raise ValueError("directory is empty: give a store directory")
    if store.is_global(store.read_provenance(directory)):
        return GlobalResult(directory, oat, output)
    if oat is not None:
        raise ValueError(f"oat sets an OAT store beside a global one; {directory} is an OAT "
                         "store")
    return StudyResult(directory, output)


def write_report(directory: str | Path, output: str | None = None,
                 oat: str | Path | None = None, *, dpi: float = 150) -> dict:
    """Write the report of a store into it (report.md, report.json, figures).

    Parameters
    ----------
    directory, output, oat
        As for `open_result`.
    dpi : float
        Resolution of the OAT figures (150 reads on a slide; 300 for print).

    Returns
    -------
    dict
        ``global`` (bool), ``report`` (the report's dict), ``markdown`` (its text),
        ``json`` (what ``report --json`` prints) and ``files`` (the names written).

    Example
    -------
    >>> write_report("results/quick")["files"]   # doctest: +SKIP
    ['report.md', 'report.json', 'rms.png', 'si.png']
    """
    result = open_result(directory, output, oat)
    if isinstance(result, GlobalResult):
        rep, text = gsa_report.write(directory, oat, output)
        return {"global": True, "report": rep, "markdown": text,
                "json": gsa_report.to_json(rep), "files": gsa_report.report_files(rep)}
    rep, text = report.write(directory, output, dpi=dpi)
    return {"global": False, "report": rep, "markdown": text, "json": report.to_json(rep),
            "files": report.report_files(rep)}


def compare_stores(directory: str | Path, other: str | Path, output: str | None = None) -> dict:
    """Two stores of the same plan compared as one: every model of `other` against the
    first model (the reference) of `directory`.

    Parameters
    ----------
    directory, other : str or Path
        Two stores of the same design, parameters, levels or samples and base point.
    output : str
        The output compared.

    Returns
    -------
    dict
        ``report`` (the comparison, `compare.reports.against.build`), ``markdown`` and
        ``json`` (with the keys of a store's own ``agreement``).

    Raises
    ------
    StoreError
        A store cannot be read, or the plans differ (naming the first difference).

    Example
    -------
    >>> compare_stores("results/ode", "results/mbs")["json"]["agreement"]   # doctest: +SKIP
    """
    rep = against.build(directory, other, output)
    return {"report": rep, "markdown": against.markdown(rep), "json": against.to_json(rep)}
