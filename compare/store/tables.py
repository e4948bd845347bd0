"""The table formats of a store: columns, headers, the check of a row, the two layouts.

`OATTable` is the OAT sweep's layout (one row per model x parameter x level), `GlobalTable`
a global design's (one row per model x sample); `table_of(record)` gives a record's. The
check of a row is a CRC-32 of its cells and of the study's identity (`digest`).
"""

from __future__ import annotations

import csv
import functools
import hashlib
import io
import json
import math
import zlib

from firetruck_core.response import STATUSES, WITH_RESULT


from compare.analysis import methods
from compare.analysis.designs import level_value

from .errors import StoreError
from .record import (FORMAT, FORMAT_2, FORMAT_3, GLOBAL_FORMAT, GLOBAL_FORMAT_1,
                     GLOBAL_FORMAT_3, is_global, truck_parameters)

RESULTS = "results.csv"
# Formats 1-3 (the stores before the models declared their outputs): the metrics a truck's
# run recorded beside the spec's RMS, one column each in format 3 (a user's model left them
# empty). Written out, not taken from METRICS: a metric added since is not in those stores.
METRIC_COLUMNS = ("rms_wk", "vdv_wk", "crest_wk", "peak")
LEGACY_OUTPUTS = ("rms", *METRIC_COLUMNS)
COLUMNS_1 = ("model", "kinematics", "param", "level_pct", "value", "rms", "status",
             "reason", "wall_s", "steps", "function_evaluations")
DATA_COLUMNS_2 = (*COLUMNS_1, "error_estimate")
COLUMNS_2 = (*DATA_COLUMNS_2, "check")
DATA_COLUMNS = (*DATA_COLUMNS_2, *METRIC_COLUMNS)
COLUMNS = (*DATA_COLUMNS, "check")
# The headers a table can have: (data columns, has a check column, check covers the identity).
HEADERS = {COLUMNS: (DATA_COLUMNS, True, True)}
HEADERS_2 = {COLUMNS_2: (DATA_COLUMNS_2, True, True),
             (*COLUMNS_1, "check"): (COLUMNS_1, True, False),  # format 1
             COLUMNS_1: (COLUMNS_1, False, False)}  # format 1, before the check column
# Not in the check, so that two runs of one plan give byte-identical files apart
# from this column (timing is not a result).
UNCHECKED = ("wall_s",)
# What identifies a row of the OAT table. Everything that keys rows goes through a table's key.
KEY_COLUMNS = ("model", "param", "level_pct")


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)  # round-trips exactly
    return " ".join(str(value).split())  # one line per row, whatever the reason text holds


def check(cells: dict[str, str], sweep: str | None = None,
          columns: tuple[str, ...] = DATA_COLUMNS) -> str:
    """CRC-32 of a row's cells as written (all but UNCHECKED) and of the sweep's `digest`
    (None: the format 1 check, cells only), 8 hex digits."""
    parts = ([sweep] if sweep is not None else []) + [cells[c] for c in columns
                                                      if c not in UNCHECKED]
    return f"{zlib.crc32(chr(0x1f).join(parts).encode('utf-8')):08x}"


def _optional(text: str, kind):
    return None if text == "" else kind(text)


def _check_outcome(row: dict, output: str, nonnegative: bool) -> None:
    """The rules of a row: ok or uncertain (a result whose accuracy check fell short) with a
    finite output, failed without; a sane error estimate, which an uncertain row needs.
    (Stores written before "uncertain" existed hold ok and failed only: they read as
    before.)"""
    status = row["status"]
    if status not in STATUSES:
        raise ValueError(f"status {status!r} is not one of {', '.join(STATUSES)}")
    y = row[output]
    if status in WITH_RESULT and (y is None or not math.isfinite(y) or (nonnegative and y < 0)):
        raise ValueError(f"status {status} without a finite {output}"
                         + (" >= 0" if nonnegative else ""))
    if status == "failed" and y is not None:
        raise ValueError(f"status failed with an {output}")
    e = row["error_estimate"]
    if e is not None and not (math.isfinite(e) and e >= 0):
        raise ValueError(f"error_estimate {e!r} is not a finite number >= 0")
    if status == "uncertain" and e is None:
        raise ValueError("status uncertain without an error_estimate")


OUTCOME_COLUMNS = ("status", "reason", "wall_s", "steps", "function_evaluations",
                   "error_estimate")


class _Table:
    """What both table layouts share: the outcome cells of a row, and the output columns.

    Format 4 (`newest`): one column per output the models declare (the record's
    `outputs`), named by it. A store of an older format keeps its layout, and a resume
    keeps it so: format 3 holds a truck's `rms` (`output`: the column of the model's own
    output) and its METRIC_COLUMNS, formats before it (`legacy`) the RMS only.
    """

    newest: str  # format 4: the declared outputs
    previous: str  # format 3: rms and the metric columns
    legacy: str  # the format before the metric columns
    output: str  # formats 1-3: the column of the model's own output

    def __init__(self, record: dict):
        self.record = record
        # A plan's record (no format yet) is a new store: the newest layout.
        fmt = record.get("format", self.newest)
        self.declared = fmt == self.newest
        self.metrics = fmt == self.previous or (self.previous is None and fmt != self.legacy
                                                and not self.declared)
        self.format = fmt if self.declared or self.metrics else self.legacy
        self.metric_columns = METRIC_COLUMNS if self.metrics else ()
        if self.declared:
            self.output_info = dict(record["outputs"])
            self.value_columns = {o: o for o in self.output_info}
        else:
            self.output_info = None
            self.value_columns = {None: self.output, **{c: c for c in self.metric_columns}}
        self.output_columns = tuple(self.value_columns.values())

    @property
    def trucks(self) -> bool:
        """Whether the store's models are the trucks' parameter set (`record.truck_parameters`;
        in formats 1-3, their metric columns)."""
        return all(truck_parameters(self.record, m) for m in self.record["plan"]["models"])

    @property
    def outputs(self) -> tuple[str, ...]:
        """The outputs a study in this layout can be analysed by (`--output NAME`), the
        default first."""
        if self.declared:
            return tuple(self.output_info)
        return LEGACY_OUTPUTS if self.metrics and self.trucks else ("rms",)

    def column(self, output: str | None) -> str:
        """The column holding `output` (None: the default output); StoreError (a ValueError)
        naming the outputs this store holds otherwise."""
        output = self.outputs[0] if output is None else output
        if output in self.outputs:
            return output if self.declared or output != "rms" else self.output
        if self.declared or output not in LEGACY_OUTPUTS:
            raise StoreError(f"unknown output {output!r}; this store holds "
                             f"{', '.join(self.outputs)}")
        if not self.trucks:
            raise StoreError(f"output {output!r} is a truck's metric; model "
                             f"{self.record['plan']['models'][0]!r} has one output (its "
                             "value): choose rms")
        raise StoreError(f"output {output!r} is not in this store: it is in format "
                         f"{self.record['format']!r}, written before the stores recorded "
                         f"{', '.join(METRIC_COLUMNS)}, and holds rms only; sweep into a new "
                         "--out for the other outputs")

    def _clash(self, names, fixed) -> None:
        """ValueError for an output or parameter named as another column of the table."""
        seen = set(fixed)
        for n in names:
            if n in seen:
                raise ValueError(f"output {n!r} has the name of another column of the store; "
                                 "rename it")
            seen.add(n)

    def _outcome(self, cells: dict) -> dict:
        """The cells every table has after its design's: the outputs, what the run says."""
        return {**{c: _optional(cells[c], float) for c in self.output_columns},
                "status": cells["status"],
                "reason": cells["reason"], "wall_s": float(cells["wall_s"]),
                "steps": _optional(cells["steps"], int),
                "function_evaluations": _optional(cells["function_evaluations"], int),
                "error_estimate": _optional(cells.get("error_estimate", ""), float)}

    def _check(self, row: dict) -> None:
        """The rules of a row: a result (ok, uncertain) has every output finite (those
        declared never negative >= 0), a failed run none. Formats 1-3: an RMS is never
        negative (a user model's output, in its place, may be); a truck's run with a
        result has every metric (finite, >= 0), any other run none."""
        if self.declared:
            first = self.output_columns[0]
            _check_outcome(row, first, self.output_info[first]["nonnegative"])
            for c in self.output_columns[1:]:
                _check_value(row, c, self.output_info[c]["nonnegative"],
                             row["status"] in WITH_RESULT)
            return
        truck = truck_parameters(self.record, row["model"])  # formats 1-3: by its name
        _check_outcome(row, self.output, nonnegative=truck)
        for c in self.metric_columns:
            x = row[c]
            if truck and row["status"] in WITH_RESULT and (x is None or not math.isfinite(x)
                                                           or x < 0):
                raise ValueError(f"status {row['status']} without a finite {c} >= 0")
            if (not truck or row["status"] == "failed") and x is not None:
                raise ValueError(f"a {c} in a row of a failed run or of a model that is no "
                                 "truck")

    def _identity_outputs(self) -> dict:
        return {"outputs": self.record["outputs"]} if self.declared else {}


def _check_value(row: dict, column: str, nonnegative: bool, result: bool) -> None:
    """One more output of a row of format 4: finite (>= 0 if so declared) with a result,
    empty without."""
    x = row[column]
    if result and (x is None or not math.isfinite(x) or (nonnegative and x < 0)):
        raise ValueError(f"status {row['status']} without a finite {column}"
                         + (" >= 0" if nonnegative else ""))
    if not result and x is not None:
        raise ValueError(f"status failed with a {column}")


class OATTable(_Table):
    """The OAT table: one row per model x parameter x level, sorted by model and parameter
    in plan order, then level. Format 4: a column per declared output; formats 1-3: the
    output in `rms` (a user model's too) and a kinematics column."""

    newest, previous, legacy, output = FORMAT, FORMAT_3, FORMAT_2, "rms"

    def __init__(self, record: dict):
        super().__init__(record)
        if self.declared:
            fixed = ("model", "param", "level_pct", "value", "kinematics", *OUTCOME_COLUMNS,
                     "check")
            self._clash(self.output_columns, fixed)
            self.columns = ("model", "param", "level_pct", "value", *self.output_columns,
                            *OUTCOME_COLUMNS)
            self.headers = {(*self.columns, "check"): (self.columns, True, True)}
        else:
            self.columns = DATA_COLUMNS if self.metrics else DATA_COLUMNS_2
            self.headers = HEADERS if self.metrics else HEADERS_2

    def key(self, row: dict) -> tuple:
        """The key of a row: a sweep has one row per key (model, param, level)."""
        return tuple(row[c] for c in KEY_COLUMNS)

    def sort(self, rows) -> list[dict]:
        plan = self.record["plan"]
        model_rank = {m: i for i, m in enumerate(plan["models"])}
        param_rank = {p: i for i, p in enumerate(plan["params"])}
        return sorted(rows, key=lambda r: (model_rank[r["model"]], param_rank[r["param"]],
                                           r["level_pct"]))

    def task_columns(self, model: str, sample) -> dict:
        """The design's cells of the row a run of `model` at `sample` makes."""
        kinematics = self.record["plan"]["kinematics"][model]
        if self.declared and not kinematics:  # a model without kinematics: none in its rows
            return dict(sample.descriptor)
        return {"kinematics": kinematics, **sample.descriptor}

    def identity(self) -> dict:
        """What makes two records the same sweep: the plan (without the options as given:
        their effect is in the settings), the parameter values, the effective settings and
        (format 4) the outputs."""
        plan = self.record["plan"]
        return {"plan": {k: plan[k] for k in ("models", "kinematics", "params", "levels")},
                "parameter_set": self.record["parameter_set"]["values"],
                "settings": self.record["settings"], **self._identity_outputs()}

    def parse(self, cells: dict) -> dict:
        row = {"model": cells["model"], "param": cells["param"],
               "level_pct": int(cells["level_pct"]), "value": float(cells["value"]),
               **self._outcome(cells)}
        if not self.declared:
            row["kinematics"] = cells["kinematics"]
        elif self.record["plan"]["kinematics"].get(row["model"]):
            # format 4 has no kinematics column: a truck's row says the plan's (in memory)
            row["kinematics"] = self.record["plan"]["kinematics"][row["model"]]
        self._check(row)
        return row

    def mismatch(self, row: dict) -> str | None:
        """How a row disagrees with the sweep's plan (model, kinematics, param, level, value)."""
        record = self.record
        plan, key = record["plan"], self.key(row)
        if row["model"] not in plan["models"]:
            return f"row {key}: model {row['model']!r} is not in the plan"
        if row["param"] not in plan["params"]:
            return f"row {key}: parameter {row['param']!r} is not in the plan"
        if row["level_pct"] not in plan["levels"]:
            return f"row {key}: level {row['level_pct']} % is not in the plan"
        if not self.declared and row["kinematics"] != plan["kinematics"][row["model"]]:
            return (f"row {key}: kinematics {row['kinematics']!r}, the plan's are "
                    f"{plan['kinematics'][row['model']]!r}")
        value = level_value(record["parameter_set"]["values"][row["param"]], row["level_pct"])
        if row["value"] != value:
            return (f"row {key}: value {row['value']!r}, the plan's is {value!r} "
                    f"({row['level_pct']} % of the base value)")
        return None


class GlobalTable(_Table):
    """The table of a global design (Morris, Sobol'): one row per model x sample, keyed by
    (model, sample id), sorted by model, then sample; a column per varied parameter holds
    the sample's value, then a column per declared output (formats 1-3: `output`, the
    model's output, a truck's RMS, and the metric columns)."""

    newest, previous, legacy, output = GLOBAL_FORMAT, None, GLOBAL_FORMAT_1, "output"

    def __init__(self, record: dict):
        super().__init__(record)
        self.params = tuple(record["design"]["params"])
        fixed = ("model", "sample", "check", *OUTCOME_COLUMNS)
        if not self.declared:
            fixed = (*fixed, "output", *self.metric_columns)
        clash = sorted(set(self.params) & {*fixed, *self.output_columns})
        if clash:
            raise ValueError(f"parameter {clash[0]!r} has the name of a column of the store; "
                             "rename it")
        if self.declared:
            self._clash(self.output_columns, fixed)
        # (formats 1-3: the metric columns after the outcome's, as they were written)
        self.columns = (("model", "sample", *self.params, *self.output_columns,
                         *OUTCOME_COLUMNS) if self.declared else
                        ("model", "sample", *self.params, "output", *OUTCOME_COLUMNS,
                         *self.metric_columns))
        self.headers = {(*self.columns, "check"): (self.columns, True, True)}

    @functools.cached_property
    def matrix(self):
        """The design's samples (regenerated from its seed: the rows must match them)."""
        return methods.from_record(self.record["design"]).matrix

    def key(self, row: dict) -> tuple:
        return row["model"], row["sample"]

    def sort(self, rows) -> list[dict]:
        model_rank = {m: i for i, m in enumerate(self.record["plan"]["models"])}
        return sorted(rows, key=lambda r: (model_rank[r["model"]], int(r["sample"])))

    def task_columns(self, model: str, sample) -> dict:
        return {"sample": sample.id, **sample.descriptor}

    def identity(self) -> dict:
        """The design (from format 3 on without the size of a design that grows: a larger
        one of the same seed is the same study grown), the plan, the parameter values, the
        settings, (format 4) the outputs."""
        plan = self.record["plan"]
        design = dict(self.record["design"])
        if self.format in (self.newest, GLOBAL_FORMAT_3) \
                and methods.METHODS[design["method"]].GROWS:
            design.pop(methods.METHODS[design["method"]].SIZE_KEY)
        return {"design": design,
                "plan": {k: plan[k] for k in ("models", "kinematics", "params")},
                "parameter_set": self.record["parameter_set"]["values"],
                "settings": self.record["settings"], **self._identity_outputs()}

    def parse(self, cells: dict) -> dict:
        if not cells["sample"].isdigit() or cells["sample"] != str(int(cells["sample"])):
            raise ValueError(f"sample id {cells['sample']!r} is not a row number")
        row = {"model": cells["model"], "sample": cells["sample"],
               **{p: float(cells[p]) for p in self.params}, **self._outcome(cells)}
        self._check(row)
        return row

    def mismatch(self, row: dict) -> str | None:
        """How a row disagrees with the design (model, sample id, the sample's values)."""
        key = self.key(row)
        if row["model"] not in self.record["plan"]["models"]:
            return f"row {key}: model {row['model']!r} is not in the study"
        i = int(row["sample"])
        if i >= len(self.matrix):
            return f"row {key}: the design has {len(self.matrix)} samples"
        for p, x in zip(self.params, self.matrix[i]):
            if row[p] != float(x):
                return f"row {key}: {p} = {row[p]!r}, the design's sample has {float(x)!r}"
        return None


def table_of(record: dict) -> OATTable | GlobalTable:
    """The table layout of a store's record: a global design's, or the OAT sweep's."""
    return GlobalTable(record) if is_global(record) else OATTable(record)



def sort_rows(rows, record: dict) -> list[dict]:
    """Deterministic order (OAT: model, parameter in plan order, level; global: model,
    sample)."""
    return table_of(record).sort(rows)


def digest(record: dict) -> str:
    """A fingerprint of the sweep's identity, part of every row's check."""
    text = json.dumps(table_of(record).identity(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def accepted_digests(record: dict) -> list[str]:
    """The sweep digests a row of the store may be checked with: its own, and for a global
    store of format 1 or 2 that grew (whose identity holds the size) those of the sizes it
    had (a row written before it grew, until the table is next written)."""
    out = [digest(record)]
    if is_global(record) and record.get("format") not in (GLOBAL_FORMAT, GLOBAL_FORMAT_3):
        for g in record.get("grown", []):
            out.append(digest({**record, "design": {**record["design"], g["key"]: g["from"]}}))
    return out


OPTIONAL_COLUMNS = ("error_estimate", *METRIC_COLUMNS)


def format_rows(rows, record: dict) -> str:
    sweep, table = digest(record), table_of(record)
    out = io.StringIO()
    writer_ = csv.writer(out, lineterminator="\n")
    writer_.writerow((*table.columns, "check"))
    for row in rows:
        # (rows made before a column existed have no such key: an empty cell)
        cells = {c: _cell(row.get(c) if c in OPTIONAL_COLUMNS else row[c])
                 for c in table.columns}
        writer_.writerow([*cells.values(), check(cells, sweep, table.columns)])
    return out.getvalue()
