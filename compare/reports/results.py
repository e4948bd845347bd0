"""A study's result read from its store: tables, indices, agreement, figures, reports.

`StudyResult` (an OAT store) and `GlobalResult` (a global design's) are what
`compare.OAT(...).run()` and `compare.Morris(...).run()` return and what
`compare.open_result(DIR)` reads; `write_report` writes a store's report files;
`compare_stores` compares two stores of the same plan.
"""

from __future__ import annotations

import functools
from pathlib import Path

from compare import store
from compare.analysis import gsa
from compare.analysis.sensitivity import SET_NAMES, SETS
from compare.reports import against
from compare.reports import gsa as gsa_report
from compare.reports import oat as report
from compare.reports import oat_figures
from compare.store import StoreError


class _Result:
    """What a study's result read from its store offers whatever the design: the models,
    the table, the output analysed, the report (built on first use by `_build`), and
    `sweep`, what the run that made it did (None when read from a store)."""

    def __init__(self, directory: str | Path, output: str = "rms",
                 sweep=None):
        self.directory = Path(directory)
        self._output = output
        self.sweep = sweep
        provenance = store.read_provenance(directory)
        if store.is_global(provenance) != self._global:
            held = ("an OAT sweep", "a global study")[not self._global]
            reader = ("compare.StudyResult", "compare.GlobalResult")[not self._global]
            raise StoreError(f"{directory} holds {held}: read it with {reader} or python -m "
                             "compare report")
        store.table_of(provenance).column(output)  # an output it does not hold: said now

    @functools.cached_property
    def report(self) -> dict:
        """The report of the store (tables, indices, agreement), as a dict."""
        return self._build(self._output)

    @property
    def models(self) -> list[str]:
        """The study's models, the reference first."""
        return self.report["provenance"]["plan"]["models"]

    @property
    def output(self) -> str:
        """The output analysed (one of `outputs`)."""
        return self.report["output"]

    @property
    def outputs(self) -> tuple[str, ...]:
        """The outputs the store holds (a store of the format before the metrics: rms)."""
        return self.report["outputs"]

    @property
    def table(self):
        """One row per run, as the store holds them (pandas DataFrame)."""
        import pandas as pd

        return pd.DataFrame(self.report["rows"])

    def report_command(self) -> str:
        """The command that prints this result's report.

        Returns
        -------
        str
            ``python -m compare report DIR [--output NAME]``.
        """
        return report.report_command(str(self.directory), self._output)


class GlobalResult(_Result):
    """A finished (or partial) global study (Morris, Sobol', eFAST, delta, PAWN) read from
    its store.

    Parameters
    ----------
    directory : str or Path
        The store (`compare.Morris(...).run(DIR)`, `python -m compare gsa ... --out DIR`).
    oat : str or Path, optional
        An OAT store whose fuzzy ranking goes beside the global one (default DIR/oat if it
        is a store).
    output : str
        The output analysed (one the store holds; default the spec's rms).
    sweep : compare.engine.sweep.SweepResult, optional
        What the run that made the result did (set by `.run`).

    Raises
    ------
    StoreError
        Not a store, a damaged one, an OAT store, or an output it does not hold.

    Example
    -------
    >>> result = GlobalResult("results/morris")          # doctest: +SKIP
    >>> result.indices().loc["analytic"].sort_values("rank").head(3)  # doctest: +SKIP
    """

    _global = True

    def __init__(self, directory: str | Path, oat: str | Path | None = None,
                 output: str = "rms", sweep=None):
        self.oat = oat
        super().__init__(directory, output, sweep)

    def _build(self, output: str) -> dict:
        return gsa_report.build(self.directory, self.oat, output)

    @property
    def method(self) -> str:
        """The design's method ("morris", "sobol", "fast", "delta", "pawn")."""
        return self.report["method"]

    def indices(self):
        """The indices of every model and parameter.

        Returns
        -------
        pandas.DataFrame
            Indexed by (model, param): the method's indices with their 95 % intervals and
            the rank by the main index (ST or mu_star); empty for a model without indices.
        """
        import pandas as pd

        records = []
        for m, r in self.report["results"].items():
            if r["indices"] is None:
                continue
            rank = {p: i + 1 for i, p in enumerate(gsa.ranking(r["indices"], self.method))}
            records += [{"model": m, "param": p, **x, "rank": rank[p]}
                        for p, x in r["indices"].items()]
        return pd.DataFrame(records).set_index(["model", "param"]) if records else pd.DataFrame()

    def agreement(self):
        """The second model's indices and rank against the first's.

        Returns
        -------
        pandas.DataFrame or None
            Indexed by param; None with one model. The rank correlations are in
            ``self.report["agreement"]``, every model's in ``self.report["agreements"]``.
        """
        import pandas as pd

        agr = self.report["agreement"]
        if agr is None:
            return None
        a, b = agr["models"]
        records = []
        for p, r in agr["params"].items():
            row = {"param": p, f"rank_{a}": r["rank"][0], f"rank_{b}": r["rank"][1]}
            for k in ("mu_star", "S1", "ST", "delta", "median"):
                if k in r:
                    row.update({f"{k}_{a}": r[k][0], f"{k}_{b}": r[k][1],
                                f"{k}_diff": r[f"{k}_diff"],
                                f"{k}_within_conf": r[f"{k}_within_conf"]})
            records.append(row)
        return pd.DataFrame(records).set_index("param")

    def versus_oat(self):
        """The global ranking beside the OAT fuzzy ranking of the OAT store.

        Returns
        -------
        pandas.DataFrame or None
            Indexed by (model, param): the global rank, the OAT rank over the OAT store's
            whole range and within this study's bounds, whether they disagree; None without
            an OAT store (the rank correlations are in ``self.report["oat"]``).
        """
        import pandas as pd

        versus = self.report["oat"]
        if versus is None:
            return None
        records = []
        for m, both in versus["models"].items():
            for p, x in (both["whole"] or {"params": {}})["params"].items():
                inside = (both["within"] or {"params": {}})["params"].get(p, {})
                records.append({"model": m, "param": p, "global_rank": x["global_rank"],
                                "oat_rank": x["oat_rank"], "disagree": x["disagree"],
                                "oat_rank_within": inside.get("oat_rank"),
                                "disagree_within": inside.get("disagree")})
        return pd.DataFrame(records).set_index(["model", "param"])

    def figures(self):
        """The report's figures.

        Returns
        -------
        tuple of matplotlib.figure.Figure
            (the mu*-sigma plane or the S1/ST bars,).
        """
        return (gsa_report.figure(self.report),)

    def plot_indices(self, ax=None, model: str | None = None):
        """The method's index figure on `ax`.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw (a new Figure's Axes if None).
        model : str, optional
            One model's indices (default every model's, overlaid).

        Returns
        -------
        matplotlib.axes.Axes
            `ax`: the mu*-sigma plane (Morris; mu* bars for groups of several parameters,
            which have no sigma) or bars of the indices with their 95 % intervals.

        Example
        -------
        >>> GlobalResult("results/morris").plot_indices()   # doctest: +SKIP
        """
        return gsa_report.plot_indices(self.report, ax, model)

    def plot_convergence(self, ax=None, model: str | None = None, index: str | None = None):
        """An index of each factor against the number of samples it is recomputed from.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw (a new Figure's Axes if None).
        model : str, optional
            Whose runs (default the first model's).
        index : str, optional
            One of the method's convergence indices (default its main one).

        Returns
        -------
        matplotlib.axes.Axes
            `ax`, with each factor's estimates and 95 % intervals at every subset size.

        Example
        -------
        >>> GlobalResult("results/sobol").plot_convergence(index="S1")   # doctest: +SKIP
        """
        return gsa_report.plot_convergence(self.report, ax, model, index)

    def plot_s2(self, ax=None, model: str | None = None):
        """Sobol's second-order indices as a heatmap on `ax`.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw (a new Figure's Axes if None).
        model : str, optional
            Whose indices (default the first model's).

        Returns
        -------
        matplotlib.axes.Axes
            `ax`, one cell per pair (bold: beyond its 95 % interval from 0).

        Example
        -------
        >>> GlobalResult("results/sobol").plot_s2()   # doctest: +SKIP
        """
        return gsa_report.plot_s2(self.report, ax, model)

    @property
    def warnings(self) -> list[str]:
        """What must not be read past in the indices, one line each (empty: nothing)."""
        return self.report["warnings"]

    def convergence(self):
        """The main indices recomputed on growing subsets of the runs already made.

        Returns
        -------
        pandas.DataFrame
            Indexed by (model, factor, size): each convergence index and its interval, and
            whether it has settled; empty for eFAST (it has none).

        Example
        -------
        >>> GlobalResult("results/sobol").convergence().loc["analytic"]   # doctest: +SKIP
        """
        import pandas as pd

        records = []
        for m, r in self.report["results"].items():
            conv = r["convergence"]
            if not conv:
                continue
            for f, series in conv["indices"].items():
                for i, n in enumerate(conv["sizes"]):
                    records.append({"model": m, "factor": f, "size": n,
                                    **{k: v[i] for k, v in series.items()},
                                    **{f"settled_{k}": v for k, v in
                                       conv["settled"][f].items()}})
        return (pd.DataFrame(records).set_index(["model", "factor", "size"]) if records
                else pd.DataFrame())

    def summary(self) -> str:
        """The study in one line.

        Returns
        -------
        str
            Each model's three most influential parameters by the main index, the
            warnings, and the command for the whole report.
        """
        return gsa_report.summary_line(self.report, self.report_command())

    def write_report(self) -> Path:
        """Write report.md, report.json and the figures into the store.

        Returns
        -------
        Path
            report.md's path.
        """
        gsa_report.write(self.directory, self.oat, self.output)
        return self.directory / report.REPORT_MD


class StudyResult(_Result):
    """A finished (or partial) OAT study read from its store.

    Parameters
    ----------
    directory : str or Path
        The store (`compare.OAT(...).run(DIR)`, `python -m compare sweep ... --out DIR`).
    output : str
        The output analysed (one the store holds: rms, rms_wk, vdv_wk, crest_wk, peak for
        the trucks; default the spec's rms).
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
        """Write report.md, report.json and the figures into the store.

        Returns
        -------
        Path
            report.md's path.
        """
        report.write(self.directory, self.output)
        return self.directory / report.REPORT_MD


def open_result(directory: str | Path, output: str = "rms",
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


def write_report(directory: str | Path, output: str = "rms",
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
                "json": gsa_report.to_json(rep),
                "files": [report.REPORT_MD, report.REPORT_JSON,
                          *gsa_report.figure_names(rep)]}
    rep, text = report.write(directory, output, dpi=dpi)
    return {"global": False, "report": rep, "markdown": text, "json": report.to_json(rep),
            "files": [report.REPORT_MD, report.REPORT_JSON, report.RMS_PNG, report.SI_PNG]}


def compare_stores(directory: str | Path, other: str | Path, output: str = "rms") -> dict:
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
