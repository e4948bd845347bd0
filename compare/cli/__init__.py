"""The command line: `python -m compare COMMAND ...`, a thin shell over the API and the studies.

Each command parses its options, makes one call of `compare.api` or `compare.studies`,
prints, and returns its exit code (`compare.cli.commands`). The names below load on first
use, so that `python -m compare` installs its signal handling (`compare.cli.interrupts`)
before the models (numba, Exudyn) are imported.
"""

from compare.cli.options import (EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK,
                                 EXIT_STORE_WRITE, UsageError)

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_OK", "EXIT_STORE_WRITE",
           "UsageError", "build_parser", "main"]


def __getattr__(name):
    if name in ("build_parser", "main"):
        from compare.cli import commands

        return getattr(commands, name)
    raise AttributeError(f"module 'compare.cli' has no attribute {name!r}")
