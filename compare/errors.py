"""The errors of the engine, in one place: what a study, a store or a run refuses, and why.

A leaf module: it imports nothing of `compare`, so that every layer (analysis, store,
engine, reports, api, studies, cli) may import it. The command line's wording of an
argument's error (``--seed -1: ...``) is the CLI's (`compare.cli.options.flag_message`).
"""

from __future__ import annotations

from firetruck_core.files import WriteError

__all__ = ["ArgumentError", "ModelError", "ModelExited", "RunFailed", "RunTimedOut", "StoreError",
           "StoreLocked", "StoreWriteError", "WriteError"]

_NO_VALUE = object()


class ArgumentError(ValueError):
    """A bad value of one argument of a study, named as Python names it.

    Parameters
    ----------
    argument : str
        The argument's name (params, levels, bounds, range, trajectories, samples, seed,
        method, output).
    problem : str
        What is wrong.
    value : object, optional
        The value given, where the message shows it.

    Example
    -------
    >>> str(ArgumentError("seed", "need a whole number from 0 to 9", -1))
    'seed=-1: need a whole number from 0 to 9'
    """

    def __init__(self, argument: str, problem: str, value=_NO_VALUE):
        self.argument, self.problem, self.value = argument, problem, value
        self.given = value is not _NO_VALUE
        super().__init__(f"{argument}={value!r}: {problem}" if self.given
                         else f"{argument}: {problem}")

    def __reduce__(self):
        return type(self), (self.argument, self.problem, self.value)


class ModelError(ValueError):
    """A model that cannot be used as one: not importable, no `parameters`, a bad
    declaration (`outputs`, `units`), models that cannot share a study."""


class RunFailed(RuntimeError):
    """A run failed: called as a bare model, it has no number to return (its reason)."""


class ModelExited(Exception):
    """A model called sys.exit or os._exit during a run (a failed run, not the tool's exit)."""


class RunTimedOut(Exception):
    """A model's run went past its wall budget (its `max_wall_s`)."""


class StoreError(ValueError):
    """The directory holds something other than this study, or a damaged one (refused)."""


class StoreWriteError(StoreError, WriteError):
    """A store file could not be written (disk full, read-only); the previous file is intact.
    Both a StoreError and an OSError (`WriteError`)."""


class StoreLocked(StoreError):
    """Another sweep is writing into the store (its holder is named)."""
