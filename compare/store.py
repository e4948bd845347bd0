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

Formats: "firetruck-oat sweep store 3" (this one: a truck's run records every
metric of firetruck_core.metrics.METRICS, `rms` and one column each for
`METRIC_COLUMNS`, so that a report can analyse any of them: `--output NAME`),
"... 2" (before: rms only; check column mandatory, the check covers the sweep
identity, `error_estimate` column) and "... 1" (checks over the cells only, or no
check column in its first version). A store keeps the layout it was created
with: a format 2 store is read and resumed as it is (rms only), a format 1 store
is upgraded to format 2 on its next resume. A global study's store is
"firetruck global sensitivity store 2" (with the metric columns) or "... 1"
(without); its rows must also match the design's samples, regenerated from the
seed (a user's model is not imported to read a store).
"""

from __future__ import annotations

import contextlib
import csv
import errno
import fcntl
import functools
import hashlib
import io
import json
import math
import os
import socket
import stat
import tempfile
import time
import zlib
from datetime import datetime, timezone
from pathlib import Path

from firetruck_core.metrics import METRICS
from firetruck_core.parameters import NAMES, ParameterSet

from . import designs, models
from .designs import level_value
from .plan import MAX_LEVEL_PCT, Plan
from .provenance import git_revision, platform_record, versions

RESULTS = "results.csv"
PROVENANCE = "provenance.json"
LOCK = "store.lock"
FORMAT = "firetruck-oat sweep store 3"
FORMAT_2 = "firetruck-oat sweep store 2"
FORMAT_1 = "firetruck-oat sweep store 1"
# The metrics a truck's run records beside the spec's RMS (firetruck_core.metrics), one
# column each from format 3 on (a user's model leaves them empty).
METRIC_COLUMNS = tuple(m for m in METRICS if m != "rms")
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
GLOBAL_FORMAT = "firetruck global sensitivity store 2"
GLOBAL_FORMAT_1 = "firetruck global sensitivity store 1"
OAT_FORMATS, GLOBAL_FORMATS = (FORMAT, FORMAT_2, FORMAT_1), (GLOBAL_FORMAT, GLOBAL_FORMAT_1)


class StoreError(ValueError):
    """The directory holds something other than this sweep, or a damaged one (refused)."""


class StoreWriteError(StoreError):
    """A store file could not be written (disk full, read-only); the previous file is intact."""


class StoreLocked(StoreError):
    """Another sweep is writing into the store (its holder is named)."""


def now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


_UMASK = os.umask(0)
os.umask(_UMASK)
_FILE_MODE = 0o666 & ~_UMASK  # what open() would give a new file


# -- files ----------------------------------------------------------------------

class _Exists(Exception):
    """An exclusive write found the file already there."""


@contextlib.contextmanager
def atomic_path(path: Path, *, exclusive: bool = False):
    """A temporary path in `path`'s directory; on a clean exit it replaces `path` at once.

    For writers that need a file name (matplotlib's savefig): readers see the old or the new
    file, never a part. With `exclusive`, `path` is only created, never replaced (a hard
    link fails if it exists; _Exists). OSError (disk full, unwritable) becomes
    StoreWriteError; the temporary file is removed whatever happens.
    """
    path = Path(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        os.close(fd)
        yield Path(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.chmod(tmp, _FILE_MODE)  # mkstemp makes it 0600; a store is meant to be shared
        if exclusive:
            _link_new(Path(tmp), path)
        else:
            os.replace(tmp, path)
    except BaseException as exc:
        if isinstance(exc, OSError):
            raise StoreWriteError(f"cannot write {path}: {exc.strerror or exc}") from None
        raise
    finally:
        if tmp and os.path.exists(tmp):
            os.unlink(tmp)


def _link_new(tmp: Path, path: Path) -> None:
    try:
        os.link(tmp, path)
    except FileExistsError:
        raise _Exists from None
    except OSError as exc:
        if exc.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK):
            raise
        if path.exists():  # a file system without hard links: as exclusive as it can be
            raise _Exists from None
        os.replace(tmp, path)


def write_atomic(path: Path, text: str, *, exclusive: bool = False) -> bool:
    """Write `text` to `path` so that readers see the old or the new file, never a part.

    With `exclusive`, only if `path` does not exist yet; returns False (nothing written) if
    it does.
    """
    try:
        with atomic_path(path, exclusive=exclusive) as tmp:
            with open(tmp, "w", encoding="utf-8", newline="") as f:
                f.write(text)
    except _Exists:
        return False
    return True


def read_regular_file(path: str | Path, max_bytes: int | None = None) -> bytes:
    """The bytes of a regular file; ValueError (naming it) for anything else.

    A FIFO would block, a device such as /dev/zero never end, a directory has no text:
    only regular files are read, at most `max_bytes` of them.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # a FIFO must not block the open
    except OSError as exc:
        raise ValueError(f"cannot read {str(path)!r}: {exc.strerror}") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = ("a directory" if stat.S_ISDIR(mode) else "a FIFO (named pipe)"
                    if stat.S_ISFIFO(mode) else "a device" if stat.S_ISCHR(mode) or
                    stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode) else "special")
            raise ValueError(f"{str(path)!r} is {kind}, not a regular file")
        with os.fdopen(os.dup(fd), "rb") as f:
            data = f.read() if max_bytes is None else f.read(max_bytes + 1)
    except OSError as exc:
        raise ValueError(f"cannot read {str(path)!r}: {exc.strerror}") from None
    finally:
        os.close(fd)
    if max_bytes is not None and len(data) > max_bytes:
        raise ValueError(f"{str(path)!r} is larger than {max_bytes} bytes")
    return data


def decode_text(data: bytes, path: str | Path) -> str:
    """UTF-8 text of a file's bytes (a leading byte-order mark is dropped); ValueError naming
    the file and the first bad byte otherwise."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{str(path)!r} is not UTF-8 text (byte 0x{data[exc.start]:02x} at "
                         f"offset {exc.start})") from None
    return text[1:] if text.startswith("\ufeff") else text


def _read_store_file(path: Path) -> str:
    """A store file's text (exactly as this tool writes it: UTF-8, no byte-order mark)."""
    try:
        data = read_regular_file(path)
        if data.startswith(b"\xef\xbb\xbf"):
            raise ValueError(f"{str(path)!r} begins with a byte-order mark (this tool writes none)")
        return decode_text(data, path)
    except ValueError as exc:
        raise StoreError(str(exc)) from None


def _make_dir(directory: Path) -> None:
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StoreError(f"cannot create the store {directory}: {exc.strerror}") from None


# -- the lock -------------------------------------------------------------------

LOCK_TRIES, LOCK_RETRY_S = 10, 0.05  # a reader's brief shared lock is not a writer


class Lock:
    """The writer's hold on a store: `flock` on `store.lock`, holder info in the file.

    `stale`: the holder info a previous writer left behind without releasing the lock (it
    died: the kernel released it). `problem`: why no OS lock could be taken (a file system
    without flock); the writer then goes on unlocked and says so.
    """

    def __init__(self, path: Path, fd: int, stale: dict | None, problem: str | None):
        self.path, self.fd, self.stale, self.problem = path, fd, stale, problem

    def record(self) -> dict:
        """For the session log."""
        return {"lock": "unavailable: " + self.problem if self.problem else "flock",
                **({"stale_lock": self.stale} if self.stale else {})}

    def release(self) -> None:
        if self.fd is None:
            return
        # Unlink while still holding it: a writer that opened the old file notices (inode).
        with contextlib.suppress(OSError):
            os.unlink(self.path)
        os.close(self.fd)
        self.fd = None


def _holder_info(fd: int) -> dict | None:
    try:
        text = os.pread(fd, 4096, 0).decode("utf-8", errors="replace").strip()
        info = json.loads(text) if text else None
    except (OSError, ValueError):
        return {"host": "?", "pid": "?", "started": "?"} if text else None
    return info if isinstance(info, dict) else None


def describe_holder(info: dict | None) -> str:
    if not info:
        return "a process that left no holder information"
    return (f"host {info.get('host', '?')}, pid {info.get('pid', '?')}, "
            f"started {info.get('started', '?')}")


NO_FLOCK = (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL)


def acquire(directory: str | Path) -> Lock:
    """Take the store's writer lock (creating the directory); StoreLocked if it is held."""
    directory = Path(directory)
    _make_dir(directory)
    path = directory / LOCK
    for attempt in range(LOCK_TRIES):
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, _FILE_MODE)
        except OSError as exc:
            raise StoreWriteError(f"cannot write {path}: {exc.strerror}") from None
        problem = None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder_info(fd)
            os.close(fd)
            if attempt + 1 < LOCK_TRIES:
                time.sleep(LOCK_RETRY_S)
                continue
            raise StoreLocked(f"{directory} is being written by another sweep "
                              f"({describe_holder(holder)}); wait for it to end or stop it, "
                              "or use another --out") from None
        except OSError as exc:
            if exc.errno not in NO_FLOCK:
                os.close(fd)
                raise StoreWriteError(f"cannot lock {path}: {exc.strerror}") from None
            problem = f"flock on {path}: {exc.strerror}"
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if not same:  # its holder released and removed it after we opened it: again
            os.close(fd)
            continue
        stale = _holder_info(fd)
        info = json.dumps({"host": socket.gethostname(), "pid": os.getpid(), "started": now()})
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, (info + "\n").encode(), 0)
            os.fsync(fd)
        except OSError as exc:
            os.close(fd)
            raise StoreWriteError(f"cannot write {path}: {exc.strerror}") from None
        return Lock(path, fd, stale, problem)
    raise StoreLocked(f"{directory}: cannot take the lock {path} (it keeps being replaced)")


@contextlib.contextmanager
def locked(directory: str | Path):
    """The writer lock for the duration of a `with` block."""
    lock = acquire(directory)
    try:
        yield lock
    finally:
        lock.release()


def writer(directory: str | Path) -> dict | None:
    """The holder info of a sweep writing into the store now, or None (no writer, or unknown
    on a file system without flock). For readers: takes no lock for longer than a moment."""
    try:
        fd = os.open(Path(directory) / LOCK, os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return _holder_info(fd) or {}
    except OSError:
        return None
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


# -- rows -----------------------------------------------------------------------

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
    """The rules of a row: ok with a finite output, failed without; a sane error estimate."""
    if row["status"] not in ("ok", "failed"):
        raise ValueError(f"status {row['status']!r} is neither ok nor failed")
    y = row[output]
    if row["status"] == "ok" and (y is None or not math.isfinite(y) or (nonnegative and y < 0)):
        raise ValueError(f"status ok without a finite {output}" + (" >= 0" if nonnegative else ""))
    if row["status"] == "failed" and y is not None:
        raise ValueError(f"status failed with an {output}")
    e = row["error_estimate"]
    if e is not None and not (math.isfinite(e) and e >= 0):
        raise ValueError(f"error_estimate {e!r} is not a finite number >= 0")


OUTCOME_COLUMNS = ("status", "reason", "wall_s", "steps", "function_evaluations",
                   "error_estimate")


class _Table:
    """What both table layouts share: the outcome cells of a row, and the metric columns.

    A store keeps the layout it was created with: one written before the metric columns
    (`legacy`, or older) holds the spec's RMS only (`outputs`), and a resume keeps it so.
    `output` is the column of the model's own output (a truck's RMS).
    """

    newest: str  # the format with the metric columns
    legacy: str  # the format before them
    output: str

    def __init__(self, record: dict):
        self.record = record
        # A plan's record (no format yet) is a new store: the newest layout.
        self.metrics = record.get("format", self.newest) == self.newest
        self.format = self.newest if self.metrics else self.legacy
        self.metric_columns = METRIC_COLUMNS if self.metrics else ()

    @property
    def trucks(self) -> bool:
        return all(m in models.TRUCKS for m in self.record["plan"]["models"])

    @property
    def outputs(self) -> tuple[str, ...]:
        """The outputs a study in this layout can be analysed by (`--output NAME`)."""
        return METRICS if self.metrics and self.trucks else ("rms",)

    def column(self, output: str) -> str:
        """The column holding `output`; StoreError (a ValueError) naming the outputs this
        store holds otherwise."""
        if output in self.outputs:
            return self.output if output == "rms" else output
        if output not in METRICS:
            raise StoreError(f"unknown output {output!r}; choose from {', '.join(METRICS)}")
        if not self.trucks:
            raise StoreError(f"output {output!r} is a truck's metric; model "
                             f"{self.record['plan']['models'][0]!r} has one output (its "
                             "value): choose rms")
        raise StoreError(f"output {output!r} is not in this store: it is in format "
                         f"{self.record['format']!r}, written before the stores recorded "
                         f"{', '.join(METRIC_COLUMNS)}, and holds rms only; sweep into a new "
                         "--out for the other outputs")

    def _outcome(self, cells: dict) -> dict:
        """The cells every table has after its design's: the output, what the run says,
        the metrics."""
        return {self.output: _optional(cells[self.output], float), "status": cells["status"],
                "reason": cells["reason"], "wall_s": float(cells["wall_s"]),
                "steps": _optional(cells["steps"], int),
                "function_evaluations": _optional(cells["function_evaluations"], int),
                "error_estimate": _optional(cells.get("error_estimate", ""), float),
                **{c: _optional(cells[c], float) for c in self.metric_columns}}

    def _check(self, row: dict) -> None:
        """The rules of a row. An RMS is never negative; a user model's output, in its place,
        may be. A truck's ok run has every metric (finite, >= 0); any other run none."""
        truck = row["model"] in models.TRUCKS
        _check_outcome(row, self.output, nonnegative=truck)
        for c in self.metric_columns:
            x = row[c]
            if truck and row["status"] == "ok" and (x is None or not math.isfinite(x) or x < 0):
                raise ValueError(f"status ok without a finite {c} >= 0")
            if (not truck or row["status"] == "failed") and x is not None:
                raise ValueError(f"a {c} in a row of a failed run or of a model that is no "
                                 "truck")


class OATTable(_Table):
    """The OAT table: one row per model x parameter x level, sorted by model and parameter
    in plan order, then level; the output column is `rms` (a user model's output)."""

    newest, legacy, output = FORMAT, FORMAT_2, "rms"

    def __init__(self, record: dict):
        super().__init__(record)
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
        return {"kinematics": self.record["plan"]["kinematics"][model], **sample.descriptor}

    def identity(self) -> dict:
        """What makes two records the same sweep: the plan (without the options as given:
        their effect is in the settings), the parameter values and the effective settings."""
        plan = self.record["plan"]
        return {"plan": {k: plan[k] for k in ("models", "kinematics", "params", "levels")},
                "parameter_set": self.record["parameter_set"]["values"],
                "settings": self.record["settings"]}

    def parse(self, cells: dict) -> dict:
        row = {"model": cells["model"], "kinematics": cells["kinematics"],
               "param": cells["param"], "level_pct": int(cells["level_pct"]),
               "value": float(cells["value"]), **self._outcome(cells)}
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
        if row["kinematics"] != plan["kinematics"][row["model"]]:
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
    the sample's value, `output` the model's output (a truck's RMS)."""

    newest, legacy, output = GLOBAL_FORMAT, GLOBAL_FORMAT_1, "output"

    def __init__(self, record: dict):
        super().__init__(record)
        self.params = tuple(record["design"]["params"])
        clash = sorted(set(self.params) & {"model", "sample", "output", "check",
                                           *OUTCOME_COLUMNS, *self.metric_columns})
        if clash:
            raise ValueError(f"parameter {clash[0]!r} has the name of a column of the store; "
                             "rename it")
        self.columns = ("model", "sample", *self.params, "output", *OUTCOME_COLUMNS,
                        *self.metric_columns)
        self.headers = {(*self.columns, "check"): (self.columns, True, True)}

    @functools.cached_property
    def matrix(self):
        """The design's samples (regenerated from its seed: the rows must match them)."""
        return designs.from_record(self.record["design"]).matrix

    def key(self, row: dict) -> tuple:
        return row["model"], row["sample"]

    def sort(self, rows) -> list[dict]:
        model_rank = {m: i for i, m in enumerate(self.record["plan"]["models"])}
        return sorted(rows, key=lambda r: (model_rank[r["model"]], int(r["sample"])))

    def task_columns(self, model: str, sample) -> dict:
        return {"sample": sample.id, **sample.descriptor}

    def identity(self) -> dict:
        plan = self.record["plan"]
        return {"design": self.record["design"],
                "plan": {k: plan[k] for k in ("models", "kinematics", "params")},
                "parameter_set": self.record["parameter_set"]["values"],
                "settings": self.record["settings"]}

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
    return GlobalTable(record) if "design" in record else OATTable(record)


def output_column(output: str, record: dict, directory: str | Path | None = None) -> str:
    """The column holding `output` in the store a study of `record` writes: the store at
    `directory` if it holds this study (an older one may hold rms only), else a new one.
    StoreError (a ValueError) naming the outputs it holds otherwise: said before a sweep
    runs, not after."""
    layout = record
    if directory is not None and (Path(directory) / PROVENANCE).is_file():
        with contextlib.suppress(StoreError):  # a damaged or another store: the sweep says so
            stored = read_provenance(directory)
            if difference(stored, record) is None:
                layout = stored
    return table_of(layout).column(output)


def sort_rows(rows, record: dict) -> list[dict]:
    """Deterministic order (OAT: model, parameter in plan order, level; global: model,
    sample)."""
    return table_of(record).sort(rows)


def digest(record: dict) -> str:
    """A fingerprint of the sweep's identity, part of every row's check."""
    text = json.dumps(table_of(record).identity(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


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


def predates_check(provenance: dict) -> bool:
    """Whether a store may lack the check column: format 1 with no session logged by the code
    that wrote checks (its sessions carry the engine record: "executor")."""
    return provenance["format"] == FORMAT_1 and not any(
        "executor" in s for s in provenance["sessions"])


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
    try:
        # errors="replace": a damaged byte fails its row's check instead of the file
        data = read_regular_file(path)
    except ValueError as exc:
        raise StoreError(str(exc)) from None
    if data.startswith(b"\xef\xbb\xbf"):
        raise StoreError(f"{path}: begins with a byte-order mark (this tool writes none)")
    lines = data.decode("utf-8", errors="replace").split("\n")
    try:
        header = tuple(next(csv.reader(lines[:1]), []))
    except csv.Error as exc:  # e.g. a carriage return in it
        raise StoreError(f"{path}: the header is not a CSV line ({exc})") from None
    table = table_of(provenance)
    expected = [*table.columns, "check"]
    if header not in table.headers:
        raise StoreError(f"{path}: unexpected header {list(header)}; expected {expected}")
    columns, checked, with_identity = table.headers[header]
    if provenance["format"] == table.format and header != tuple(expected):
        raise StoreError(f"{path}: header {list(header)} is not that of {table.format!r} "
                         f"(which {PROVENANCE} says this store is): expected {expected}")
    if not checked and not predates_check(provenance):
        raise StoreError(f"{path}: the check column is missing, but {PROVENANCE} says the "
                         "store was written with it; the table was edited")
    sweep = digest(provenance) if with_identity else None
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
            if checked and cells["check"] != check(cells, sweep, columns):
                raise ValueError("its check does not match its cells and this sweep")
            row = table.parse(cells)
            mismatch = table.mismatch(row)
            if mismatch:
                raise ValueError(mismatch)
        except (ValueError, KeyError, csv.Error) as exc:
            rejected.append(f"{path}, line {n}: not a valid row ({exc})")
            continue
        key = table.key(row)
        if key in found or key in twice:
            rejected.append(f"{path}, line {n}: row {key} appears twice")
            if key in found:
                first, _ = found.pop(key)
                rejected.append(f"{path}, line {first}: row {key} appears twice")
            twice.add(key)
            continue
        found[key] = (n, row)
    return [row for _, row in found.values()], rejected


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
    write_atomic(path, format_rows(table, stored))
    _written[str(path.resolve())] = (_signature(path), sweep, table)
    return table


# -- provenance -----------------------------------------------------------------

def _type_name(value) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean",
            int: "a number", float: "a number", type(None): "null"}.get(type(value), "?")


def _expect(path: Path, where: str, value, kinds: tuple, what: str):
    """`value` if it is of one of `kinds` (a boolean is not a number); StoreError otherwise."""
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        raise StoreError(f"{path}: {where} is {_type_name(value)}, expected {what}")
    return value


def validate_provenance(data, path: Path) -> dict:
    """`data` if it is a complete, consistent provenance record; StoreError naming the first
    problem otherwise (so that no later step meets a missing key or a wrong type)."""
    if not isinstance(data, dict) or data.get("format") not in (*OAT_FORMATS, *GLOBAL_FORMATS):
        raise StoreError(f"{path}: not a sweep provenance file (format {FORMAT!r} or "
                         f"{GLOBAL_FORMAT!r} expected)")
    is_global = data["format"] in GLOBAL_FORMATS
    for key in ("plan", "parameter_set", "settings", "sessions", "created", "git_revision",
                *(("design",) if is_global else ())):
        if key not in data:
            raise StoreError(f"{path}: the key {key!r} is missing")
    plan = _expect(path, "plan", data["plan"], (dict,), "an object")
    for key in ("models", "params", "kinematics", *(() if is_global else ("levels",))):
        if key not in plan:
            raise StoreError(f"{path}: the key 'plan.{key}' is missing")
    _expect(path, "plan.options", plan.get("options", {}), (dict,), "an object")
    for key, kind in (("models", str), ("params", str), ("levels", int)):
        items = _expect(path, f"plan.{key}", plan.get(key, []), (list,), "a list")
        for item in items:
            _expect(path, f"an item of plan.{key}", item, (kind,),
                    "a string" if kind is str else "a whole number")
    if any(not 1 <= x <= MAX_LEVEL_PCT for x in plan.get("levels", [])):
        raise StoreError(f"{path}: plan.levels must be in 1..{MAX_LEVEL_PCT} %")
    pset = _expect(path, "parameter_set", data["parameter_set"], (dict,), "an object")
    values = _expect(path, "parameter_set.values", pset.get("values"), (dict,), "an object")
    for key in ("name", "citation"):
        _expect(path, f"parameter_set.{key}", pset.get(key), (str,), "a string")
    trucks = [m in models.TRUCKS for m in plan["models"]]
    if not plan["models"] or (any(trucks) and not all(trucks)):
        raise StoreError(f"{path}: plan.models must be one or more trucks "
                         f"({', '.join(models.MODELS)}) or models of one kind of yours")
    if all(trucks):
        _validate_truck_values(path, values)
    else:
        _validate_user_values(path, plan, values)
    if is_global:
        _validate_design(path, data["design"], plan, values)
    elif all(trucks):
        try:
            # The plan's own checks: known models and parameters, increasing levels, every
            # value of the plan in its parameter's range.
            Plan(models=tuple(plan["models"]), params=tuple(plan["params"]),
                 levels=tuple(plan["levels"]), base=ParameterSet(values))
        except ValueError as exc:
            raise StoreError(f"{path}: the plan is not valid: {exc}") from None
    elif list(plan["levels"]) != sorted(set(plan["levels"])) or len(plan["levels"]) < 2:
        raise StoreError(f"{path}: plan.levels must be two or more increasing whole percents")
    kinematics = _expect(path, "plan.kinematics", plan["kinematics"], (dict,), "an object")
    settings = _expect(path, "settings", data["settings"], (dict,), "an object")
    for m in plan["models"]:
        offered = models.KINEMATICS.get(m, ("",))  # a user's model has none
        if kinematics.get(m) not in offered:
            raise StoreError(f"{path}: plan.kinematics of {m!r} is {kinematics.get(m)!r}, "
                             f"expected one of {', '.join(map(repr, offered))}")
        _expect(path, f"settings.{m}", settings.get(m), (dict,), "an object")
    if set(kinematics) != set(plan["models"]):
        raise StoreError(f"{path}: plan.kinematics names other models than plan.models")
    sessions = _expect(path, "sessions", data["sessions"], (list,), "a list")
    for s in sessions:
        _expect(path, "a session", s, (dict,), "an object")
    _expect(path, "created", data["created"], (str,), "a string")
    _expect(path, "git_revision", data["git_revision"], (str, type(None)), "a string or null")
    return data


def _validate_truck_values(path: Path, values: dict) -> None:
    unknown = sorted(set(values) - set(NAMES))
    if unknown:
        raise StoreError(f"{path}: parameter_set.values has an unknown parameter {unknown[0]!r}")
    missing = [n for n in NAMES if n not in values]
    if missing:
        raise StoreError(f"{path}: parameter_set.values is missing {', '.join(missing)}")


def _validate_user_values(path: Path, plan: dict, values: dict) -> None:
    """A user's model is not imported to read its store: its values are checked as numbers."""
    for name, value in values.items():
        _expect(path, f"parameter_set.values.{name}", value, (int, float), "a number")
        if not math.isfinite(value):
            raise StoreError(f"{path}: parameter_set.values.{name} is not finite")
    unknown = [p for p in plan["params"] if p not in values]
    if unknown:
        raise StoreError(f"{path}: plan.params has {unknown[0]!r}, which has no base value")


def _validate_design(path: Path, design, plan: dict, values: dict) -> None:
    _expect(path, "design", design, (dict,), "an object")
    try:
        designs.from_record(design)
    except (ValueError, KeyError, TypeError) as exc:
        raise StoreError(f"{path}: the design is not valid ({type(exc).__name__}: "
                         f"{exc})") from None
    if design["params"] != plan["params"]:
        raise StoreError(f"{path}: design.params and plan.params differ")
    unknown = [p for p in plan["params"] if p not in values]
    if unknown:
        raise StoreError(f"{path}: design.params has {unknown[0]!r}, which has no base value")


def read_provenance(directory: str | Path) -> dict:
    path = Path(directory) / PROVENANCE
    if not path.exists() and not path.is_symlink():
        raise StoreError(f"{directory} is not a sweep store: cannot read {PROVENANCE} "
                         "(No such file or directory)")
    text = _read_store_file(path)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise StoreError(f"{path}: invalid JSON ({exc})") from None
    except RecursionError:
        raise StoreError(f"{path}: invalid JSON (nested too deeply)") from None
    return validate_provenance(data, path)


def difference(stored: dict, wanted: dict) -> str | None:
    """The first difference between two sweep identities, in words; None if the same sweep.

    Settings are compared as they take effect, not as given on the command line: an option
    given at its default value is the same sweep.
    """
    kinds = [("a global study", "an OAT sweep")["design" not in r] for r in (stored, wanted)]
    if kinds[0] != kinds[1]:
        return f"it holds {kinds[0]}, and {kinds[1]} is requested"
    a, b = table_of(stored).identity(), table_of(wanted).identity()
    for key in sorted(set(a.get("design", {})) | set(b.get("design", {}))):
        if a["design"].get(key) != b["design"].get(key):
            return (f"design {key} differs (stored {_short(a['design'].get(key))}, "
                    f"requested {_short(b['design'].get(key))})")
    for key in a["plan"]:
        if a["plan"][key] != b["plan"][key]:
            return f"plan {key} differ (stored {_short(a['plan'][key])}, " \
                   f"requested {_short(b['plan'][key])})"
    for name in sorted(set(a["parameter_set"]) | set(b["parameter_set"])):
        if a["parameter_set"].get(name) != b["parameter_set"].get(name):
            return (f"parameter set differs: {name} = {a['parameter_set'].get(name)!r} stored, "
                    f"{b['parameter_set'].get(name)!r} requested")
    for model in sorted(set(a["settings"]) | set(b["settings"])):
        old, new = a["settings"].get(model, {}), b["settings"].get(model, {})
        for key in sorted(set(old) | set(new)):
            if old.get(key) != new.get(key):
                return (f"{model} settings differ: {key} = {old.get(key)!r} stored, "
                        f"{new.get(key)!r} requested")
    return None


def _short(value) -> str:
    if isinstance(value, list) and len(value) > 6:
        return f"[{', '.join(map(str, value[:3]))}, ..., {value[-1]}] ({len(value)} items)"
    return repr(value)


def _write_provenance(directory: Path, provenance: dict, *, exclusive: bool = False) -> bool:
    return write_atomic(directory / PROVENANCE, json.dumps(provenance, indent=2) + "\n",
                        exclusive=exclusive)


def open_store(directory: str | Path, record: dict) -> tuple[list[dict], list[str]]:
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
        _make_dir(directory)
        provenance = {
            "format": table_of(record).format,
            "created": now(),
            **record,
            "versions": versions(record["plan"]["models"], global_design="design" in record),
            "platform": platform_record(),
            "git_revision": git_revision(),
            "sessions": [],
        }
        if _write_provenance(directory, provenance, exclusive=True):
            write_rows(directory, [], record)
            return [], []
    stored = read_provenance(directory)
    diff = difference(stored, record)
    if diff:
        raise StoreError(f"{directory} holds a different sweep: {diff}; "
                         "use another --out directory")
    rows, rejected = load_rows(directory, stored)
    layout = table_of(stored)  # a format 1 store: format 2's (its rows have no metrics)
    write_atomic(directory / RESULTS, format_rows(layout.sort(rows), stored))
    if stored["format"] != layout.format:
        stored["upgraded"] = [*stored.get("upgraded", []),
                              {"from": stored["format"], "at": now()}]
        stored["format"] = layout.format
        _write_provenance(directory, stored)
    return rows, rejected


def log_session(directory: str | Path, started: str, new_runs: int, engine: dict,
                output: str | None, revision: str | None) -> None:
    """Append one sweep session (time, runs, engine, the output its summary analysed, the
    code revision it started with, versions) to the provenance."""
    directory = Path(directory)
    provenance = read_provenance(directory)
    provenance["sessions"].append({
        "started": started, "finished": now(), "new_runs": new_runs, **(engine or {}),
        **({"output": output} if output else {}),
        "git_revision": revision,
        "versions": versions(provenance["plan"]["models"],
                             global_design="design" in provenance)})
    _write_provenance(directory, provenance)
