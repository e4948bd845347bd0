"""A model of yours behind the model protocol (compare.engine.protocol): loaded by
MODULE:NAME or wrapped from an object at hand, once, at the edge.

`UserModel` answers what the engine asks of every model (`name`, `parameters`, `outputs`
with their units, `units`, `nonnegative`, `thread_safe`, `max_wall_s`, `validate`,
`default_params`, `groups`, `record`) from what your object declares (all optional but
`parameters` and the call: see `compare.engine.protocol.Model`). It travels to pool and
Dask workers as its "MODULE:NAME" string; they import it. Its record holds the SHA-256 of
its module's source files, so that a resume after the code changed is refused.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib
import math
import numbers
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from firetruck_core.jsonio import jsonable

from compare.engine import guard
from compare.engine.protocol import DEFAULT_OUTPUT, Outcome
from compare.errors import ModelError
from compare.store.record import name_problem

def _import(ref: str):
    """The object "MODULE:NAME" names (NAME may be dotted); ValueError saying what is wrong."""
    module_name, sep, attr = ref.partition(":")
    if not sep or not module_name or not attr:
        raise ValueError(f"model {ref!r}: expected analytic, mbs, both or MODULE:NAME")
    try:
        with guard.no_exit():  # a module that exits at import is refused, not our exit
            obj = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if not (exc.name and (module_name + ".").startswith(exc.name + ".")):
            raise ValueError(f"model {ref!r}: module {module_name!r} imports what is not "
                             f"installed ({exc})") from None
        raise ValueError(f"model {ref!r}: cannot import module {module_name!r} ({exc}); "
                         "make it importable: run from the folder that holds it, or put "
                         "that folder on PYTHONPATH (or sys.path)") from None
    except (Exception, guard.ModelExited) as exc:  # the module's own error at import
        raise ValueError(f"model {ref!r}: cannot import module {module_name!r} "
                         f"({type(exc).__name__}: {exc})") from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ValueError(f"model {ref!r}: module {module_name!r} has no "
                             f"{attr!r}") from None
    return obj


def _ref_of(obj) -> str | None:
    """"MODULE:NAME" under which a worker finds `obj` by import, or None if there is none."""
    module_name = getattr(obj, "__module__", None) or type(obj).__module__
    module = sys.modules.get(module_name)
    if module is None or module_name == "__main__":  # a script or notebook: not importable
        return None
    qualname = getattr(obj, "__qualname__", "")
    if qualname and "<" not in qualname and getattr(module, qualname.split(".")[0], None) \
            is not None and _resolves(module, qualname, obj):
        return f"{module_name}:{qualname}"
    for attr, value in vars(module).items():  # an instance bound to a module-level name
        if value is obj:
            return f"{module_name}:{attr}"
    return None


def _own_name(obj) -> str | None:
    """A function's or a class's own name (an instance: none; a lambda: none)."""
    name = getattr(obj, "__qualname__", None)
    return name if isinstance(name, str) and "<" not in name else None


def _resolves(module, qualname: str, obj) -> bool:
    target = module
    for part in qualname.split("."):
        target = getattr(target, part, None)
    return target is obj


def _check_name(where: str, kind: str, name) -> None:
    """ModelError (a ValueError) for a parameter's or output's name a store cannot hold."""
    problem = name_problem(name)
    if problem:
        raise ModelError(f"model {where}: {kind} name {name!r} {problem}; rename it")


def _check_parameters(where: str, parameters) -> dict[str, float]:
    if not isinstance(parameters, Mapping) or not parameters:
        raise ValueError(f"model {where}: `parameters` must be a non-empty mapping "
                         "name -> nominal value")
    out = {}
    for name, value in parameters.items():
        _check_name(where, "parameter", name)
        if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                or not math.isfinite(value):
            raise ValueError(f"model {where}: nominal value of {name!r} is {value!r}, "
                             "not a finite number")
        out[name] = float(value)
    return out


USER_WALL_S = 600.0  # s per run, for a model of yours that declares no max_wall_s

# What a model of yours may declare of itself (all optional), recorded in the store: its
# parameters' units, its outputs (name -> unit, the first the default), the accuracy it
# runs at (with `with_accuracy(a)`), its wall budget. `output` and `output_unit` are the
# one-output declaration of stores before `outputs` (still read).
DECLARED = ("units", "outputs", "output", "output_unit", "accuracy", "max_wall_s")
# The distributions whose versions a model's results depend on, where its source imports
# them (the store records their versions).
MATTERS = ("exudyn", "scipy", "numpy", "numba")


def declared_outputs(obj, where: str) -> dict[str, str]:
    """The outputs `obj` declares (name -> unit, in order): its `outputs`, else one output
    named by its `output` (default "output") with its `output_unit`. ModelError for a
    declaration the store cannot hold."""
    outputs = getattr(obj, "outputs", None)
    if outputs is None:
        name = getattr(obj, "output", None)
        unit = getattr(obj, "output_unit", None)
        outputs = {name if isinstance(name, str) and name else DEFAULT_OUTPUT:
                   unit if isinstance(unit, str) else ""}
    if isinstance(outputs, (list, tuple)):
        outputs = dict.fromkeys(outputs, "")
    if not isinstance(outputs, Mapping) or not outputs:
        raise ModelError(f"model {where}: `outputs` must be a non-empty mapping output name "
                         "-> unit (the first is the default output)")
    out = {}
    for name, unit in outputs.items():
        _check_name(where, "output", name)
        if not isinstance(unit, str):
            raise ModelError(f"model {where}: the unit of output {name!r} is {unit!r}, not "
                             "a string")
        out[name] = unit
    return out


def source_files(obj) -> list[Path]:
    """The source files a model's results depend on: its module's file, and every .py file
    of the package it belongs to (a helper module changed changes the model)."""
    module = sys.modules.get(getattr(obj, "__module__", None) or type(obj).__module__)
    path = getattr(module, "__file__", None)
    if not path or not path.endswith(".py"):
        return []
    path = Path(path).resolve()
    package = (getattr(module, "__package__", "") or "").split(".")[0]
    if not package:
        return [path]
    root = path.parent
    for _ in range(len(module.__name__.split(".")) - (1 if path.name != "__init__.py" else 0)
                   - 1):
        root = root.parent
    return sorted(p for p in root.rglob("*.py") if "__pycache__" not in p.parts)


def sources_record(files: list[Path]) -> dict[str, str]:
    """Each file (by name, relative to the first one's folder where it can be) -> SHA-256."""
    if not files:
        return {}
    base = files[0].parent if len(files) == 1 else Path(*_common(files))
    return {str(f.relative_to(base)) if f.is_relative_to(base) else str(f):
            hashlib.sha256(f.read_bytes()).hexdigest() for f in files}


def _common(files: list[Path]) -> tuple:
    parts = [f.parent.parts for f in files]
    out = []
    for level in zip(*parts):
        if len(set(level)) != 1:
            break
        out.append(level[0])
    return tuple(out)


def imports_that_matter(files: list[Path]) -> list[str]:
    """The distributions of MATTERS that the files import (by their source)."""
    found = set()
    for f in files:
        try:
            tree = ast.parse(f.read_text(encoding="utf-8"))
        except (SyntaxError, UnicodeDecodeError, OSError):
            continue
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level
                     else [])
            found.update(n.split(".")[0] for n in names)
    return [m for m in MATTERS if m in found]


@dataclass(frozen=True, eq=False)
class UserModel:
    """A model of yours behind the protocol: what the engine asks of any model, answered
    from what the object declares.

    Parameters
    ----------
    target : object
        Your model (`parameters` and a call, or `evaluate`).
    name : str
        Its name in the results.
    ref : str, optional
        "MODULE:NAME", how workers import it; without one (a function in a notebook) it
        runs only where the target can be pickled, and in this process always.
    parameters : dict
        Its parameters' nominal values (checked).
    outputs : dict
        Its outputs, name -> unit (checked; the first is the default output).

    Example
    -------
    >>> UserModel.load("minimal_model:model").outputs   # doctest: +SKIP
    {'angle': 'rad', 'energy': 'J', 'period': 's'}
    """

    target: object = field(repr=False)
    name: str
    ref: str | None = None
    parameters: dict = field(default_factory=dict)
    outputs: dict = field(default_factory=dict)

    kinematics = ""  # no kinematics of its own (the trucks' record has one)
    thread_safe = True  # two runs at once in threads (a model that is not says so)
    groups = None  # no natural groups of parameters (give them as a mapping)

    @property
    def nonnegative(self) -> tuple[str, ...]:
        """The outputs that are never negative: none is assumed of a model of yours."""
        return tuple(getattr(self.target, "nonnegative", ()) or ())

    @property
    def units(self) -> dict:
        """Its parameters' units (what it declares; may be empty)."""
        units = getattr(self.target, "units", None)
        return dict(units) if isinstance(units, Mapping) else {}

    @property
    def max_wall_s(self) -> float:
        """The wall budget of one run (s): the model's own `max_wall_s`, else
        `USER_WALL_S`; a run past it is a failed run (compare.engine.sweep.run_task)."""
        own = getattr(self.target, "max_wall_s", None)
        if isinstance(own, numbers.Real) and not isinstance(own, bool) and own > 0 \
                and math.isfinite(own):
            return float(own)
        return USER_WALL_S

    @classmethod
    def load(cls, ref: str) -> "UserModel":
        return _load(ref)

    @classmethod
    def wrap(cls, obj, name: str | None = None) -> "UserModel":
        """`obj` (a callable with `parameters`) as a model; its name: `name`, its own `name`
        attribute, the MODULE:NAME it is importable as, or (a function or class of the
        running script or notebook, which runs in this process) its own name."""
        try:
            declared = hasattr(obj, "parameters")
        except Exception:  # a property that raises: declared, and _of says what it raised
            declared = True
        if not (callable(obj) or hasattr(obj, "evaluate")) or not declared:
            raise ModelError(f"model {obj!r:.60} is not a model: give 'analytic', 'mbs', "
                             "'MODULE:NAME', or an object with `parameters` (name -> nominal "
                             "value) that is called with a dict of values")
        ref = _ref_of(obj)
        name = name or getattr(obj, "name", None) or ref or _own_name(obj)
        if not name:
            raise ModelError(f"model {obj!r:.60}: give it a `name` attribute (it is not "
                             "importable by MODULE:NAME, so it has no name of its own)")
        return cls._of(obj, str(name), ref)

    @classmethod
    def _of(cls, obj, name: str, ref: str | None) -> "UserModel":
        where = repr(name)
        if not callable(obj) and not hasattr(obj, "evaluate"):
            raise ModelError(f"model {where} is not callable")
        try:  # a property of the model's own: its error is the model's, in one line
            parameters = getattr(obj, "parameters", None)
        except Exception as exc:
            raise ModelError(f"model {where}: reading its `parameters` raised "
                             f"{type(exc).__name__}: {exc}") from None
        return cls(obj, name, ref, _check_parameters(where, parameters),
                   declared_outputs(obj, where))

    def evaluate(self, point: Mapping[str, float]):
        """The run at `point`: the model's own `evaluate`, else its call as an Outcome."""
        if hasattr(self.target, "evaluate"):
            return self.target.evaluate(dict(point))
        return Outcome.of_value(self.target(dict(point)), tuple(self.outputs))

    def __call__(self, point: Mapping[str, float]):
        return self.target(dict(point))

    def default_params(self) -> tuple[str, ...]:
        """The parameters a study varies unless told: all of them, in their order."""
        return tuple(self.parameters)

    def base_point(self, changes=None) -> dict[str, float]:
        """The base point: the nominal values with `changes` (each validated)."""
        base = dict(self.parameters)
        for name, value in dict(changes or {}).items():
            base[name] = self.validate(name, value)
        return base

    def parameter_set_record(self, base) -> dict:
        """The store's record of the base point."""
        return {"name": f"parameters of {self.name}", "citation": "", "values": dict(base)}

    def validate(self, name: str, value) -> float:
        if name not in self.parameters:
            raise ValueError(f"unknown parameter {name!r} of model {self.name!r}; its "
                             f"parameters: {', '.join(self.parameters)}")
        if isinstance(value, bool):
            raise ValueError(f"parameter {name!r} = {value!r} is not a finite number")
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"parameter {name!r} = {value!r} is not a finite number") from None
        if not math.isfinite(x):
            raise ValueError(f"parameter {name!r} = {x!r} is not a finite number")
        return x

    @functools.cached_property
    def _files(self) -> list[Path]:
        return source_files(self.target)

    def record(self) -> dict:
        """What the store records of the model: its MODULE:NAME, what it declares of itself
        (`units`, `outputs`, `accuracy`, `max_wall_s`), the SHA-256 of its source files
        (`sources`: a resume after they changed is refused) and the distributions of
        MATTERS its source imports (`imports`: the store records their versions)."""
        declared = {key: getattr(self.target, key, None) for key in DECLARED}
        kinds = {"units": Mapping, "outputs": Mapping, "output": str, "output_unit": str,
                 "accuracy": numbers.Real, "max_wall_s": numbers.Real}
        declared = {k: dict(v) if isinstance(v, Mapping) else v for k, v in declared.items()
                    if isinstance(v, kinds[k]) and not isinstance(v, bool)}
        sources = sources_record(self._files)
        return jsonable({"model": self.ref or self.name, **declared, "truck_parameters": False,
                         **({"sources": sources} if sources else {}),
                         **({"imports": imports_that_matter(self._files)} if sources else {})})

    def __reduce__(self):
        # Workers import the model by name (its module may hold what does not pickle).
        if self.ref is not None and self.name == self.ref:
            return _load, (self.ref,)
        return UserModel, (self.target, self.name, self.ref, self.parameters, self.outputs)


@functools.lru_cache(maxsize=None)
def _load(ref: str) -> UserModel:
    """Once per process: the model "MODULE:NAME" names."""
    return UserModel._of(_import(ref), ref, ref)
