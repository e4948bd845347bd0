"""One run of a model, guarded: what a model does besides returning its output stays the
model's fault, a failed run with its reason, never the engine's end.

`model_call(model)` is the one context every path that calls a model in this process goes
through (`sweep.run_task`, `verify`'s rungs, `simulate` of several models):

- the model's prints go to stderr, at the file-descriptor level (a C extension's too), so
  that `--json` stdout holds the JSON only;
- `sys.exit(...)` and `os._exit(...)` called from Python inside the model raise
  `ModelExited` instead of ending the process (a wrapped Fortran `STOP` that calls C's
  `exit()` cannot be caught in a process: with `--jobs N` it kills a worker, which the
  sweep records as a failed run);
- in the main thread, a model of yours is stopped at its `max_wall_s` (SIGALRM interrupts
  Python code; a call deep in C code only when it returns), `RunTimedOut`.
"""

from __future__ import annotations

import contextlib
import math
import numbers
import os
import signal
import sys
import threading

from compare.errors import ModelExited, RunTimedOut


def wall_budget(model) -> float | None:
    """The model's own `max_wall_s` (s) if it is a number > 0 and the model does not stop
    itself (`stops_itself`: the trucks' solvers keep their own budgets); None otherwise.

    Parameters
    ----------
    model : object
        A model (a UserModel reads its target's).

    Returns
    -------
    float or None
    """
    if getattr(model, "stops_itself", False):
        return None
    seconds = getattr(model, "max_wall_s", None)
    if isinstance(seconds, numbers.Real) and not isinstance(seconds, bool) \
            and math.isfinite(seconds) and seconds > 0:
        return float(seconds)
    return None


@contextlib.contextmanager
def wall_limit(seconds: float | None):
    """Raise RunTimedOut in the main thread after `seconds` (nothing elsewhere, or if None).

    Parameters
    ----------
    seconds : float or None

    Example
    -------
    >>> with wall_limit(5.0):
    ...     pass
    """
    if not seconds or threading.current_thread() is not threading.main_thread() \
            or not hasattr(signal, "SIGALRM"):
        yield
        return

    def expired(signum, frame):
        raise RunTimedOut(f"the run took longer than the model's max_wall_s of {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@contextlib.contextmanager
def prints_to_stderr():
    """Send whatever is written to stdout (Python's and file descriptor 1) to stderr.

    Example
    -------
    >>> with prints_to_stderr():
    ...     print("to stderr")
    """
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no descriptor 1 (an embedded interpreter): Python's stdout only
        saved = None
    try:
        if saved is not None:
            os.dup2(2, 1)
        with contextlib.redirect_stdout(sys.stderr):
            yield
    finally:
        sys.stderr.flush()
        if saved is not None:
            os.dup2(saved, 1)
            os.close(saved)


_LOCK = threading.Lock()
_DEPTH = [0]  # nested or concurrent guarded calls share one patch of os._exit
_REAL_EXIT = os._exit
_GUARDED = threading.local()  # whether this thread is inside a guarded call


def _exit_raises(code=0):
    """os._exit while a model runs: the model's call raises; the engine's own (a second
    Ctrl-C, a worker whose parent died) and other threads' exit as they always did."""
    caller = sys._getframe(1).f_globals.get("__name__", "")
    if not getattr(_GUARDED, "on", False) or caller.split(".")[0] == "compare":
        _REAL_EXIT(code)
    raise ModelExited(f"the model called os._exit({code!r})")


@contextlib.contextmanager
def no_exit():
    """Turn os._exit and sys.exit inside the block into ModelExited.

    Example
    -------
    >>> with no_exit():
    ...     pass
    """
    with _LOCK:
        if _DEPTH[0] == 0:
            os._exit = _exit_raises
        _DEPTH[0] += 1
    outer = getattr(_GUARDED, "on", False)
    _GUARDED.on = True
    try:
        yield
    except SystemExit as exc:
        raise ModelExited(f"the model called sys.exit({exc.code!r})") from None
    finally:
        _GUARDED.on = outer
        with _LOCK:
            _DEPTH[0] -= 1
            if _DEPTH[0] == 0:
                os._exit = _REAL_EXIT


@contextlib.contextmanager
def model_call(model, *, quiet: bool = True, wall: bool = True):
    """The guard around one run of `model` (module docstring).

    Parameters
    ----------
    model : object
        Its `max_wall_s` (`wall_budget`) bounds the run.
    quiet : bool
        Whether the model's prints go to stderr (only in the main thread: file
        descriptors are the process's).

    Example
    -------
    >>> with model_call(object()):
    ...     pass
    """
    main = threading.current_thread() is threading.main_thread()
    with contextlib.ExitStack() as stack:
        if quiet and main:
            stack.enter_context(prints_to_stderr())
        stack.enter_context(no_exit())
        stack.enter_context(wall_limit(wall_budget(model) if wall else None))
        yield
