"""The rows of a store's table: read with validation line by line, merged and written whole."""

from __future__ import annotations

import csv
import os
from pathlib import Path

from firetruck_core.files import WriteError, read_regular_file, write_text
from firetruck_core.road import CHANGED_INPUT

from .errors import StoreError, StoreWriteError
from .record import FORMAT_1, PROVENANCE, read_provenance
from .differences import difference
from .tables import RESULTS, accepted_digests, check, digest, format_rows, table_of


def write_table(path: Path, text: str, *, exclusive: bool = False) -> bool:
    """Write a store file atomically; StoreWriteError (the previous file intact) if it fails.
    With `exclusive`, only if it does not exist yet (False: nothing written)."""
    try:
        return write_text(path, text, exclusive=exclusive)
    except WriteError as exc:
        raise StoreWriteError(str(exc)) from None


def predates_check(provenance: dict) -> bool:
    """Whether a store may lack the check column: format 1 with no session logged by the code
    that wrote checks (its sessions carry the engine record: "executor")."""
    return provenance["format"] == FORMAT_1 and not any(
        "executor" in s for s in provenance["sessions"])


def failed_by_changed_input(row: dict) -> bool:
    """Whether a row is a run failed because an input file changed while the sweep ran (a
    CSV road edited): not a result of the study, so a resume (which first checks that the
    file is what the store was made with) reruns it."""
    return row["status"] == "failed" and CHANGED_INPUT in (row.get("reason") or "")


def load_rows(directory: str | Path, provenance: dict | None = None
              ) -> tuple[list[dict], list[str]]:
    """The trusted rows of results.csv, and one message per line that is not trusted.

    `provenance`: the store's own (read from the directory if None). Each line is
    parsed on its own, so a damaged line costs only its own row. A row is not
    trusted if it does not parse, fails its check, does not match the plan, or if
    its key appears on more than one line (neither copy is trusted). A bad header
    raises StoreError. No table at all is no rows: a sweep killed between creating
    the provenance and the empty table leaves that store.
    """
    directory = Path(directory)
    provenance = provenance if provenance is not None else read_provenance(directory)
    path = directory / RESULTS
    if not os.path.lexists(path):  # a dangling link is not "no table": read it and fail
        return [], []
    lines = _lines(path)
    reader = _RowReader(path, provenance, _header(path, lines[0]))
    found, rejected = {}, []  # found: key -> (line number, row)
    twice = set()
    for n, line in enumerate(lines[1:], start=2):
        if not line and n == len(lines):
            continue  # the newline that ends the file
        try:
            row = reader.row(line)
        except (ValueError, KeyError, csv.Error) as exc:
            rejected.append(f"{path}, line {n}: not a valid row ({exc})")
            continue
        key = reader.table.key(row)
        if key in found or key in twice:
            rejected.append(f"{path}, line {n}: row {key} appears twice")
            if key in found:
                first, _ = found.pop(key)
                rejected.append(f"{path}, line {first}: row {key} appears twice")
            twice.add(key)
            continue
        found[key] = (n, row)
    return [row for _, row in found.values()], rejected


def _lines(path: Path) -> list[str]:
    """The table's lines (at least one: the header's); StoreError if it cannot be read."""
    try:
        data = read_regular_file(path)
    except ValueError as exc:
        raise StoreError(str(exc)) from None
    if data.startswith(b"\xef\xbb\xbf"):
        raise StoreError(f"{path}: begins with a byte-order mark (this tool writes none)")
    # errors="replace": a damaged byte fails its row's check instead of the file
    return data.decode("utf-8", errors="replace").split("\n")


def _header(path: Path, line: str) -> tuple[str, ...]:
    try:
        return tuple(next(csv.reader([line]), []))
    except csv.Error as exc:  # e.g. a carriage return in it
        raise StoreError(f"{path}: the header is not a CSV line ({exc})") from None


class _RowReader:
    """How the lines of one table are read: its layout, its header's columns, whether they
    carry a check and whether the check covers the sweep's identity (StoreError, naming
    the file, for a header the store's format does not have)."""

    def __init__(self, path: Path, provenance: dict, header: tuple[str, ...]):
        self.table = table = table_of(provenance)
        expected = [*table.columns, "check"]
        if header not in table.headers:
            raise StoreError(f"{path}: unexpected header {list(header)}; expected {expected}")
        self.header = header
        self.columns, self.checked, with_identity = table.headers[header]
        if provenance["format"] == table.format and header != tuple(expected):
            raise StoreError(f"{path}: header {list(header)} is not that of {table.format!r} "
                             f"(which {PROVENANCE} says this store is): expected {expected}")
        if not self.checked and not predates_check(provenance):
            raise StoreError(f"{path}: the check column is missing, but {PROVENANCE} says "
                             "the store was written with it; the table was edited")
        # (a grown store of format 1 or 2: a row checked at a size the store had is trusted)
        self.sweeps = accepted_digests(provenance) if with_identity else [None]

    def row(self, line: str) -> dict:
        """The row of one line; ValueError (or KeyError, csv.Error) saying why it is not
        trusted."""
        cells = next(csv.reader([line]), [])
        if len(cells) != len(self.header):
            raise ValueError(f"{len(cells)} cells, {len(self.header)} expected")
        cells = dict(zip(self.header, cells))
        if self.checked and all(cells["check"] != check(cells, s, self.columns)
                                for s in self.sweeps):
            raise ValueError("its check does not match its cells and this sweep")
        row = self.table.parse(cells)
        mismatch = self.table.mismatch(row)
        if mismatch:
            raise ValueError(mismatch)
        return row


def read_rows(directory: str | Path, provenance: dict | None = None) -> list[dict]:
    """The rows of results.csv, validated; StoreError if any row is not trusted."""
    rows, rejected = load_rows(directory, provenance)
    if rejected:
        more = f" (and {len(rejected) - 1} more)" if len(rejected) > 1 else ""
        raise StoreError(f"{rejected[0]}{more}; rerun the sweep to redo such rows")
    return rows


# What this process last wrote to each table: (file signature, sweep digest, its rows). Every
# write makes a new file (a rename), so an unchanged signature means nobody else wrote since.
_written: dict[str, tuple[tuple, str, list[dict]]] = {}


def _signature(path: Path) -> tuple:
    st = os.stat(path)
    return st.st_ino, st.st_size, st.st_mtime_ns


def write_rows(directory: str | Path, rows, record: dict) -> list[dict]:
    """Merge `rows` into the table on disk and write it; returns the merged table.

    The table written is the trusted rows on disk plus `rows` (which win on the same key), so
    rows another process saved meanwhile are kept. If the store on disk has become a
    different sweep, StoreError: nothing is written.
    """
    directory = Path(directory)
    path = directory / RESULTS
    stored = read_provenance(directory)
    diff = difference(stored, record)
    if diff:
        raise StoreError(f"{directory} now holds a different sweep ({diff}): another process "
                         "wrote into it; stopping without writing")
    # The layout is the store's own (one written before the metric columns keeps its own).
    sweep, merged, layout = digest(record), {}, table_of(stored)
    if path.exists():
        last = _written.get(str(path.resolve()))
        if last and last[:2] == (_signature(path), sweep):  # as we left it: no need to read
            on_disk = last[2]
        else:
            on_disk = load_rows(directory, stored)[0]
        merged = {layout.key(r): r for r in on_disk}
    merged.update((layout.key(r), r) for r in rows)
    table = layout.sort(merged.values())
    write_table(path, format_rows(table, stored))
    _written[str(path.resolve())] = (_signature(path), sweep, table)
    return table
