"""The global designs by name: the one registry of the methods a study may use."""

from __future__ import annotations

from compare.analysis.designs import FAST, Morris, Sobol
from compare.analysis.given_data import PAWN, Delta
from compare.analysis.problem import Problem

METHODS = {"morris": Morris, "sobol": Sobol, "fast": FAST, "delta": Delta, "pawn": PAWN}
METHOD_NAMES = {"morris": "Morris", "sobol": "Sobol'", "fast": "eFAST", "delta": "delta",
                "pawn": "PAWN"}


def size_of(record: dict) -> int:
    """A design record's size (its SIZE_KEY's value)."""
    return record[METHODS[record["method"]].SIZE_KEY]


def from_record(record: dict):
    """The global design a store's provenance describes."""
    groups = record.get("groups")
    problem = Problem(tuple(record["params"]), tuple(tuple(b) for b in record["bounds"]),
                      None if groups is None else tuple(groups))
    method = record["method"]
    if method == "morris":
        return Morris(problem, record["trajectories"], record["num_levels"], record["seed"])
    if method in METHODS:
        return METHODS[method](problem, record["samples"], record["seed"])
    raise ValueError(f"unknown design method {method!r}")
