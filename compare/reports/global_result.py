"""A global study's result read from its store (Morris, Sobol', eFAST, delta, PAWN)."""

from __future__ import annotations

from pathlib import Path

from compare.analysis import gsa
from compare.reports import gsa as gsa_report
from compare.reports import gsa_figures
from compare.reports.result_base import StoreResult


class GlobalResult(StoreResult):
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
                 output: str | None = None, sweep=None):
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
        return gsa_figures.plot_indices(self.report, ax, model)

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
        return gsa_figures.plot_convergence(self.report, ax, model, index)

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
        return gsa_figures.plot_s2(self.report, ax, model)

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
        """Write report.md, report.json and the figures into the store (report-OUTPUT.md
        ... for an output other than the store's default).

        Returns
        -------
        Path
            The markdown report's path.
        """
        rep, _ = gsa_report.write(self.directory, self.oat, self.output)
        return self.directory / gsa_report.report_files(rep)[0]
