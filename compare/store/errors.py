"""What a store refuses, and why: the errors of `compare.errors` the store raises."""

from __future__ import annotations

from compare.errors import StoreError, StoreLocked, StoreWriteError

__all__ = ["StoreError", "StoreLocked", "StoreWriteError"]
