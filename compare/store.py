"""The results store of a sweep: a directory with results.csv and provenance.json.

results.csv is the tidy table, one row per model x parameter x level, sorted by
model and parameter in plan order, then level. provenance.json records what the
rows are: the plan, the parameter set, the settings per model (these three must
match for a resume), package versions, platform, git revision, creation time.

Every write replaces the whole file atomically (temporary file + os.replace), so
a crash leaves the previous complete file, never half a row. Rows are re-read
with validation anyway, each line on its own: a row that does not parse, breaks
the rules of a row (ok with an rms, failed without), is outside the plan,
appears twice, or whose `check` (a CRC-32 of its cells) does not match is never
trusted. `load_rows` sets such rows aside (the sweep reruns them); `read_rows`
(the report) refuses the store while it holds one. A bad header or provenance
file refuses the whole store: nothing in it can be interpreted.

A write that fails (disk full, read-only file system) raises StoreWriteError
and leaves the previous complete file in place.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
import zlib
from datetime import datetime, timezone
from pathlib import Path

from .provenance import git_revision, platform_record, versions

RESULTS = "results.csv"
PROVENANCE = "provenance.json"
FORMAT = "firetruck-oat sweep store 1"
DATA_COLUMNS = ("model", "kinematics", "param", "level_pct", "value", "rms", "status",
                "reason", "wall_s", "steps", "function_evaluations")
COLUMNS = (*DATA_COLUMNS, "check")
# Not in the check, so that two runs of one plan give byte-identical files apart
# from this column (timing is not a result).
UNCHECKED = ("wall_s",)


class StoreError(ValueError):
    """The directory holds something other than this sweep (refused, never mixed)."""


class StoreWriteError(StoreError):
    """A store file could not be written (disk full, read-only); the previous file is intact."""


def now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


_UMASK = os.umask(0)
os.umask(_UMASK)
_FILE_MODE = 0o666 & ~_UMASK  # what open() would give a new file


def write_atomic(path: Path, text: str) -> None:
    """Write `text` to `path` so that readers see the old or the new file, never a part."""
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, _FILE_MODE)  # mkstemp makes it 0600; a store is meant to be shared
        os.replace(tmp, path)
    except BaseException as exc:
        if tmp and os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise StoreWriteError(f"cannot write {path}: {exc.strerror or exc}") from None
        raise


def row_key(row: dict) -> tuple[str, str, int]:
    return row["model"], row["param"], row["level_pct"]


def sort_rows(rows, record: dict) -> list[dict]:
    """Deterministic order: model, parameter in plan order, level."""
    model_rank = {m: i for i, m in enumerate(record["plan"]["models"])}
    param_rank = {p: i for i, p in enumerate(record["plan"]["params"])}
    return sorted(rows, key=lambda r: (model_rank[r["model"]], param_rank[r["param"]],
                                       r["level_pct"]))


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)  # round-trips exactly
    return " ".join(str(value).split())  # one line per row, whatever the reason text holds


def check(cells: dict[str, str]) -> str:
    """CRC-32 of a row's cells as written (all but UNCHECKED), 8 hex digits."""
    text = "\x1f".join(cells[c] for c in DATA_COLUMNS if c not in UNCHECKED)
    return f"{zlib.crc32(text.encode('utf-8')):08x}"


def format_rows(rows) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        cells = {c: _cell(row[c]) for c in DATA_COLUMNS}
        writer.writerow([*cells.values(), check(cells)])
    return out.getvalue()


def _optional(text: str, kind):
    return None if text == "" else kind(text)


def parse_row(cells: dict) -> dict:
    row = {
        "model": cells["model"], "kinematics": cells["kinematics"], "param": cells["param"],
        "level_pct": int(cells["level_pct"]), "value": float(cells["value"]),
        "rms": _optional(cells["rms"], float), "status": cells["status"],
        "reason": cells["reason"], "wall_s": float(cells["wall_s"]),
        "steps": _optional(cells["steps"], int),
        "function_evaluations": _optional(cells["function_evaluations"], int),
    }
    if row["status"] not in ("ok", "failed"):
        raise ValueError(f"status {row['status']!r} is neither ok nor failed")
    if row["status"] == "ok" and (row["rms"] is None or not math.isfinite(row["rms"])):
        raise ValueError("status ok without a finite rms")
    if row["status"] == "failed" and row["rms"] is not None:
        raise ValueError("status failed with an rms")
    return row


def load_rows(directory: str | Path, record: dict | None = None) -> tuple[list[dict], list[str]]:
    """The trusted rows of results.csv, and one message per line that is not trusted.

    Each line is parsed on its own, so a damaged line costs only its own row.
    A row is not trusted if it does not parse, fails its check, is outside
    `record`'s plan (if given), or if its key appears on more than one line
    (neither copy is trusted). A bad header raises StoreError.
    """
    path = Path(directory) / RESULTS
    try:
        # errors="replace": a damaged byte fails its row's check instead of the file
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise StoreError(f"cannot read {path}: {exc.strerror}") from None
    lines = text.split("\n")
    header = next(csv.reader(lines[:1]), [])
    if tuple(header) not in (COLUMNS, DATA_COLUMNS):  # DATA_COLUMNS: stores written before `check`
        raise StoreError(f"{path}: unexpected header {header}; expected {list(COLUMNS)}")
    checked = tuple(header) == COLUMNS
    plan = record["plan"] if record else None
    found, rejected = {}, []  # found: key -> (line number, row)
    twice = set()
    for n, line in enumerate(lines[1:], start=2):
        if not line and n == len(lines):
            continue  # the newline that ends the file
        try:
            cells = next(csv.reader([line]), [])
            if len(cells) != len(header):
                raise ValueError(f"{len(cells)} cells, {len(header)} expected")
            cells = dict(zip(header, cells))
            if checked and cells["check"] != check(cells):
                raise ValueError("its check does not match its cells")
            row = parse_row(cells)
            if plan and (row["model"] not in plan["models"] or row["param"] not in plan["params"]
                         or row["level_pct"] not in plan["levels"]):
                raise ValueError(f"row {row_key(row)} is not in the sweep plan")
        except (ValueError, KeyError, csv.Error) as exc:
            rejected.append(f"{path}, line {n}: not a valid row ({exc})")
            continue
        if row_key(row) in found or row_key(row) in twice:
            rejected.append(f"{path}, line {n}: row {row_key(row)} appears twice")
            if row_key(row) in found:
                first, _ = found.pop(row_key(row))
                rejected.append(f"{path}, line {first}: row {row_key(row)} appears twice")
            twice.add(row_key(row))
            continue
        found[row_key(row)] = (n, row)
    return [row for _, row in found.values()], rejected


def read_rows(directory: str | Path, record: dict | None = None) -> list[dict]:
    """The rows of results.csv, validated; StoreError if any row is not trusted."""
    rows, rejected = load_rows(directory, record)
    if rejected:
        more = f" (and {len(rejected) - 1} more)" if len(rejected) > 1 else ""
        raise StoreError(f"{rejected[0]}{more}; rerun the sweep to redo such rows")
    return rows


def write_rows(directory: str | Path, rows, record: dict) -> None:
    write_atomic(Path(directory) / RESULTS, format_rows(sort_rows(rows, record)))


def read_provenance(directory: str | Path) -> dict:
    path = Path(directory) / PROVENANCE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise StoreError(f"{directory} is not a sweep store: cannot read {PROVENANCE} "
                         f"({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise StoreError(f"{path}: invalid JSON ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise StoreError(f"{path}: not a sweep provenance file (format {FORMAT!r} expected)")
    return data


def difference(stored: dict, wanted: dict) -> str | None:
    """The first difference between two sweep records, in words; None if the same sweep."""
    for key in ("models", "kinematics", "params", "levels", "options"):
        a, b = stored["plan"].get(key), wanted["plan"][key]
        if a != b:
            return f"plan {key} differ (stored {_short(a)}, requested {_short(b)})"
    a, b = stored["parameter_set"]["values"], wanted["parameter_set"]["values"]
    for name in b:
        if a.get(name) != b[name]:
            return f"parameter set differs: {name} = {a.get(name)!r} stored, {b[name]!r} requested"
    for model, settings in wanted["settings"].items():
        old = stored["settings"].get(model, {})
        for key in sorted(set(old) | set(settings)):
            if old.get(key) != settings.get(key):
                return (f"{model} settings differ: {key} = {old.get(key)!r} stored, "
                        f"{settings.get(key)!r} requested")
    return None


def _short(value) -> str:
    if isinstance(value, list) and len(value) > 6:
        return f"[{', '.join(map(str, value[:3]))}, ..., {value[-1]}] ({len(value)} items)"
    return repr(value)


def open_store(directory: str | Path, record: dict) -> tuple[list[dict], list[str]]:
    """Create the store for `record`, or reopen it for a resume.

    Returns the trusted rows on disk and one message per row set aside (see
    `load_rows`); the table is rewritten at once without those rows, which also
    proves that the store is writable before any run starts. A directory that
    holds a different sweep (plan, parameter values or settings) raises
    StoreError naming the difference.
    """
    directory = Path(directory)
    if (directory / PROVENANCE).exists() or (directory / RESULTS).exists():
        stored = read_provenance(directory)
        diff = difference(stored, record)
        if diff:
            raise StoreError(f"{directory} holds a different sweep: {diff}; "
                             "use another --out directory")
        rows, rejected = (load_rows(directory, record) if (directory / RESULTS).exists()
                          else ([], []))
        write_rows(directory, rows, record)
        return rows, rejected
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StoreError(f"cannot create the store {directory}: {exc.strerror}") from None
    models = record["plan"]["models"]
    provenance = {
        "format": FORMAT,
        "created": now(),
        **record,
        "versions": versions("mbs" if "mbs" in models else "analytic"),
        "platform": platform_record(),
        "git_revision": git_revision(),
        "sessions": [],
    }
    write_atomic(directory / PROVENANCE, json.dumps(provenance, indent=2) + "\n")
    write_rows(directory, [], record)
    return [], []


def log_session(directory: str | Path, started: str, new_runs: int,
                engine: dict | None = None) -> None:
    """Append one sweep session (time, runs, engine, code revision, versions) to the provenance."""
    directory = Path(directory)
    provenance = read_provenance(directory)
    models = provenance["plan"]["models"]
    provenance["sessions"].append({
        "started": started, "finished": now(), "new_runs": new_runs, **(engine or {}),
        "git_revision": git_revision(),
        "versions": versions("mbs" if "mbs" in models else "analytic")})
    write_atomic(directory / PROVENANCE, json.dumps(provenance, indent=2) + "\n")
