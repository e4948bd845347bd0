"""The results store of a study: a directory with results.csv and provenance.json.

results.csv is the tidy table. Its layout is the design's (`table_of(record)`):
an OAT sweep has one row per model x parameter x level, sorted by model and
parameter in plan order, then level (`OATTable`); a global design (Morris,
Sobol') one row per model x sample, keyed by (model, sample id), with a column
per varied parameter (`GlobalTable`). provenance.json records what the rows are:
the plan (and a global study's design), the parameter set, the settings per
model (their identity must match for a resume), package versions, platform, git
revision, creation time, one entry per sweep session. Everything below holds
for both layouts.

Guarantees (docs/faults.md says the same for users):

- Every write replaces a whole file atomically (temporary file + fsync +
  os.replace), so a crash leaves the previous complete file, never half a row.
- A writer merges: the table it writes is what is on disk (trusted rows) plus
  its own rows, so nothing another process saved is lost, and a writer whose
  store has meanwhile become a different sweep stops instead of mixing.
- One writer at a time: a sweep holds an OS lock (flock) on `store.lock` in the
  directory for its whole duration, with its host, pid and start time in the
  file; a second writer is refused naming it. A holder that died (kill -9) has
  its lock released by the kernel: the next writer takes it over and records
  the stale holder.
- Rows are read with validation, each line on its own: a row that does not
  parse, breaks the rules of a row (ok with an rms, failed without; a truck's
  ok run with every metric, any other run with none), does not
  match the plan (model, kinematics, parameter, level, value), appears twice,
  or whose `check` does not match is never trusted. The check is a CRC-32 of
  the row's cells and of the sweep's identity (plan, parameter values,
  settings), so a row copied from another sweep fails it. `load_rows` sets such
  rows aside (the sweep reruns them); `read_rows` (the report) refuses the
  store while it holds one.
- A damaged provenance.json or header refuses the whole store (StoreError,
  one line naming the file and what is wrong): nothing in it can be
  interpreted. A table without the check column is read only when the
  provenance says it predates the column.

A write that fails (disk full, read-only file system) raises StoreWriteError
and leaves the previous complete file in place.

Formats: "compare oat store 4" (this one: one column per output the study's models
declare, named by it, and nothing else; the record's `outputs` holds each output's unit
and whether it is never negative; no kinematics column, the plan holds each model's),
"firetruck-oat sweep store 3" (a truck's run records `rms` and one column each for
`METRIC_COLUMNS`, a model of yours its output in `rms`, so that a report can analyse any
of them: `--output NAME`),
"... 2" (before: rms only; check column mandatory, the check covers the sweep
identity, `error_estimate` column) and "... 1" (checks over the cells only, or no
check column in its first version). A store keeps the layout it was created
with: a format 2 store is read and resumed as it is (rms only), a format 1 store
is upgraded to format 2 on its next resume. A global study's store is
"compare global sensitivity store 4" (a column per declared output, as the OAT's),
"firetruck global sensitivity store 3" (with the metric columns; the size of a design
that grows is not part of its identity), "... 2" (the metric columns, the size in the
identity) or "... 1" (without the metric columns); its rows must also match the
design's samples, regenerated from the seed (a user's model is not imported to read a
store). A global study asked for at a larger size (more Morris trajectories, Sobol'
base samples, of the same seed and bounds) grows its store: the provenance records the
new size (and `grown`, the sizes it had), every run on disk is kept, and only the new
samples run; a smaller size is refused (it would leave runs out).
"""

from __future__ import annotations

__all__ = ["COLUMNS", "COLUMNS_1", "COLUMNS_2", "DATA_COLUMNS", "DATA_COLUMNS_2", "FORMAT", "FORMAT_1",
           "FORMAT_2", "FORMAT_3", "GLOBAL_FORMAT", "GLOBAL_FORMAT_1", "GLOBAL_FORMAT_2",
           "GLOBAL_FORMAT_3", "LOCK", "METRIC_COLUMNS",
           "PROVENANCE", "RESULTS", "GlobalTable", "Lock", "OATTable", "StoreError",
           "StoreLocked", "StoreWriteError", "Study", "accepted_digests", "acquire", "check", "describe_holder",
           "difference", "digest", "format_rows", "growth", "is_global", "load_rows", "locked",
           "log_session", "open_store", "output_column", "read_provenance", "read_rows",
           "sort_rows", "table_of", "validate_provenance", "write_rows", "writer"]

import contextlib
import json
from pathlib import Path

from firetruck_core.files import now

from .errors import StoreError, StoreLocked, StoreWriteError
from .lock import LOCK, Lock, acquire, describe_holder, locked, make_store_dir, writer
from .record import (FORMAT, FORMAT_1, FORMAT_2, FORMAT_3, GLOBAL_FORMAT, GLOBAL_FORMAT_1,
                     GLOBAL_FORMAT_2, GLOBAL_FORMAT_3, PROVENANCE,
                     Study, is_global, read_provenance, validate_provenance)
from .rows import failed_by_changed_input, load_rows, read_rows, write_rows, write_table
from .differences import difference, growth
from .tables import (COLUMNS, COLUMNS_1, COLUMNS_2, DATA_COLUMNS, METRIC_COLUMNS, RESULTS,
                     GlobalTable, OATTable, accepted_digests,
                     check, digest, format_rows, sort_rows, table_of)
from .tables import DATA_COLUMNS_2  # noqa: F401 (format 2, for readers of old stores)


def output_column(output: str | None, record: dict, directory: str | Path | None = None) -> str:
    """The column holding `output` in the store a study of `record` writes: the store at
    `directory` if it holds this study (an older one may hold rms only), else a new one.
    StoreError (a ValueError) naming the outputs it holds otherwise: said before a sweep
    runs, not after."""
    layout = record
    if directory is not None and (Path(directory) / PROVENANCE).is_file():
        with contextlib.suppress(StoreError):  # a damaged or another store: the sweep says so
            stored = read_provenance(directory)
            if difference(stored, record, grow=True) is None:
                layout = stored
    return table_of(layout).column(output)



def _write_provenance(directory: Path, provenance: dict, *, exclusive: bool = False) -> bool:
    return write_table(directory / PROVENANCE, json.dumps(provenance, indent=2) + "\n",
                        exclusive=exclusive)


def _readable(directory: Path, provenance: dict) -> None:
    """StoreError unless the provenance of a new store reads back as the tool reads it: a
    store is never left with a provenance.json that the tool then refuses (nothing is
    written when this fails)."""
    try:
        validate_provenance(json.loads(json.dumps(provenance)), directory / PROVENANCE)
        table_of(provenance)
    except (StoreError, ValueError, TypeError) as exc:
        raise StoreError(f"{directory}: not created, the study's record would not read back "
                         f"({exc})") from None


def open_store(directory: str | Path, record: dict, origin: dict | None = None
               ) -> tuple[list[dict], list[str]]:
    """Create the store for `record`, or reopen it for a resume (the caller holds the lock).

    Returns the trusted rows on disk and one message per row set aside (see
    `load_rows`); the table is rewritten at once without those rows, which also
    proves that the store is writable before any run starts. The provenance of a
    new store is created exclusively: of two writers creating one store at the same
    time without the lock, the second finds the first's and is compared with it. A
    format 1 store is upgraded (table first, then provenance: a crash between
    leaves a readable store). A directory that holds a different sweep raises
    StoreError naming the difference.
    """
    directory = Path(directory)
    if not (directory / PROVENANCE).exists() and not (directory / RESULTS).exists():
        provenance = {
            "format": table_of(record).format,
            "created": now(),
            **record,
            "versions": {}, "platform": {}, "git_revision": None,
            **(origin or {}),
            "sessions": [],
        }
        _readable(directory, provenance)
        make_store_dir(directory)
        if _write_provenance(directory, provenance, exclusive=True):
            write_rows(directory, [], record)
            return [], []
    stored = read_provenance(directory)
    diff = difference(stored, record, grow=True)
    if diff:
        raise StoreError(f"{directory} holds a different sweep: {diff}; "
                         "use another --out directory")
    rows, rejected = load_rows(directory, stored)
    rows = [r for r in rows if not failed_by_changed_input(r)]  # rerun: the input is back
    grown = growth(stored, record)
    if grown:  # the provenance first: until the table is rewritten, its rows still verify
        stored = {**stored, "design": {**stored["design"], grown["key"]: grown["to"]},
                  "grown": [*stored.get("grown", []), {"at": now(), **grown}]}
        _write_provenance(directory, stored)
    layout = table_of(stored)  # a format 1 store: format 2's (its rows have no metrics)
    write_table(directory / RESULTS, format_rows(layout.sort(rows), stored))
    if stored["format"] != layout.format:
        stored["upgraded"] = [*stored.get("upgraded", []),
                              {"from": stored["format"], "at": now()}]
        stored["format"] = layout.format
        _write_provenance(directory, stored)
    return rows, rejected


def log_session(directory: str | Path, started: str, new_runs: int, engine: dict,
                output: str | None, revision: str | None, versions: dict | None = None
                ) -> None:
    """Append one sweep session (time, runs, engine, the output its summary analysed, the
    code revision it started with, versions) to the provenance."""
    directory = Path(directory)
    provenance = read_provenance(directory)
    provenance["sessions"].append({
        "started": started, "finished": now(), "new_runs": new_runs, **(engine or {}),
        **({"output": output} if output else {}),
        "git_revision": revision,
        "versions": versions or {}})
    _write_provenance(directory, provenance)
