"""What every study's result read from its store offers, whatever the design."""

from __future__ import annotations

import functools
from pathlib import Path

from compare import store
from compare.reports import oat as report
from compare.store import StoreError


class StoreResult:
    """What a study's result read from its store offers whatever the design: the models,
    the table, the output analysed, the report (built on first use by `_build`), and
    `sweep`, what the run that made it did (None when read from a store)."""

    def __init__(self, directory: str | Path, output: str | None = None,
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
