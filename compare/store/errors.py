"""What a store refuses, and why: the errors every part of the store raises."""

from __future__ import annotations

from firetruck_core.files import WriteError


class StoreError(ValueError):
    """The directory holds something other than this sweep, or a damaged one (refused)."""


class StoreWriteError(StoreError, WriteError):
    """A store file could not be written (disk full, read-only); the previous file is intact."""


class StoreLocked(StoreError):
    """Another sweep is writing into the store (its holder is named)."""
