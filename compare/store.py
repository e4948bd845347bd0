"""The results store of a sweep: a directory with results.csv and provenance.json.

results.csv is the tidy table, one row per model x parameter x level, sorted by
model and parameter in plan order, then level. provenance.json records what the
rows are: the plan, the parameter set, the settings per model (these three must
match for a resume), package versions, platform, git revision, creation time.

Every write replaces the whole file atomically (temporary file + os.replace), so
a crash leaves the previous complete file, never half a row. Rows are re-read
with validation anyway: a store edited by hand that does not parse is refused.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
from datetime import datetime, timezone
from pathlib import Path

from .provenance import git_revision, platform_record, versions

RESULTS = "results.csv"
PROVENANCE = "provenance.json"
FORMAT = "firetruck-oat sweep store 1"
COLUMNS = ("model", "kinematics", "param", "level_pct", "value", "rms", "status", "reason",
           "wall_s", "steps", "function_evaluations")


class StoreError(ValueError):
    """The directory holds something other than this sweep (refused, never mixed)."""


def now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def write_atomic(path: Path, text: str) -> None:
    """Write `text` to `path` so that readers see the old or the new file, never a part."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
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


def format_rows(rows) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        writer.writerow([_cell(row[c]) for c in COLUMNS])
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


def read_rows(directory: str | Path, record: dict | None = None) -> list[dict]:
    """The rows of results.csv, validated (and checked against `record`'s plan if given)."""
    path = Path(directory) / RESULTS
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise StoreError(f"cannot read {path}: {exc.strerror}") from None
    reader = csv.DictReader(io.StringIO(text))
    if tuple(reader.fieldnames or ()) != COLUMNS:
        raise StoreError(f"{path}: unexpected header {reader.fieldnames}; expected {COLUMNS}")
    rows, seen = [], set()
    plan = record["plan"] if record else None
    for n, cells in enumerate(reader, start=2):
        try:
            if None in cells or None in cells.values():
                raise ValueError("wrong number of cells")
            row = parse_row(cells)
        except (ValueError, KeyError) as exc:
            raise StoreError(f"{path}, line {n}: not a valid row ({exc})") from None
        if plan and (row["model"] not in plan["models"] or row["param"] not in plan["params"]
                     or row["level_pct"] not in plan["levels"]):
            raise StoreError(f"{path}, line {n}: row {row_key(row)} is not in the sweep plan")
        if row_key(row) in seen:
            raise StoreError(f"{path}, line {n}: row {row_key(row)} appears twice")
        seen.add(row_key(row))
        rows.append(row)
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


def open_store(directory: str | Path, record: dict) -> list[dict]:
    """Create the store for `record`, or reopen it for a resume; returns the rows on disk.

    A directory that holds a different sweep (plan, parameter values or settings)
    raises StoreError naming the difference.
    """
    directory = Path(directory)
    if (directory / PROVENANCE).exists() or (directory / RESULTS).exists():
        stored = read_provenance(directory)
        diff = difference(stored, record)
        if diff:
            raise StoreError(f"{directory} holds a different sweep: {diff}; "
                             "use another --out directory")
        return read_rows(directory, record) if (directory / RESULTS).exists() else []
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
    return []


def log_session(directory: str | Path, started: str, new_runs: int) -> None:
    """Append one sweep session (time, code revision, versions) to the provenance."""
    directory = Path(directory)
    provenance = read_provenance(directory)
    models = provenance["plan"]["models"]
    provenance["sessions"].append({
        "started": started, "finished": now(), "new_runs": new_runs,
        "git_revision": git_revision(),
        "versions": versions("mbs" if "mbs" in models else "analytic")})
    write_atomic(directory / PROVENANCE, json.dumps(provenance, indent=2) + "\n")
