"""A user's model behind the model protocol (compare.engine.models): loaded by MODULE:NAME
or wrapped from an object at hand.

A model of yours is an object with `parameters` (name -> nominal value) that is called
with a dict of values and returns a float (or an `Outcome`, or a `Response`); it may
declare `units`, `output`, `output_unit` and `accuracy` (`DECLARED`). It travels to pool
and Dask workers as its "MODULE:NAME" string; they import it.
"""

from __future__ import annotations

import functools
import importlib
import math
import numbers
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field

from firetruck_core.jsonio import jsonable

from compare.engine import guard
from compare.engine.models import MODELS, TRUCKS, Outcome, Truck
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


def _check_parameters(where: str, parameters) -> dict[str, float]:
    if not isinstance(parameters, Mapping) or not parameters:
        raise ValueError(f"model {where}: `parameters` must be a non-empty mapping "
                         "name -> nominal value")
    out = {}
    for name, value in parameters.items():
        problem = name_problem(name)
        if problem:
            raise ValueError(f"model {where}: parameter name {name!r} {problem}; rename it")
        if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                or not math.isfinite(value):
            raise ValueError(f"model {where}: nominal value of {name!r} is {value!r}, "
                             "not a finite number")
        out[name] = float(value)
    return out


USER_WALL_S = 600.0  # s per run, for a model of yours that declares no max_wall_s

# What a model of yours may declare of itself (all optional): its parameters' units, the
# name and unit of its output, and the accuracy it runs at (with `with_accuracy(a)`).
DECLARED = ("units", "output", "output_unit", "accuracy", "max_wall_s")


@dataclass(frozen=True, eq=False)
class UserModel:
    """A user's model behind the protocol: `name`, `parameters`, `evaluate`.

    `ref` ("MODULE:NAME") is how workers import it; without one (a function in
    a notebook) it runs only where the target can be pickled, and in this
    process always.
    """

    target: object = field(repr=False)
    name: str
    ref: str | None = None
    parameters: dict = field(default_factory=dict)

    kinematics = ""  # no kinematics column of its own (the OAT table has one)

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
            raise ValueError(f"model {obj!r:.60} is not a model: give 'analytic', 'mbs', "
                             "'MODULE:NAME', or an object with `parameters` (name -> nominal "
                             "value) that is called with a dict of values")
        ref = _ref_of(obj)
        name = name or getattr(obj, "name", None) or ref or _own_name(obj)
        if not name:
            raise ValueError(f"model {obj!r:.60}: give it a `name` attribute (it is not "
                             "importable by MODULE:NAME, so it has no name of its own)")
        return cls._of(obj, str(name), ref)

    @classmethod
    def _of(cls, obj, name: str, ref: str | None) -> "UserModel":
        where = repr(name)
        if not callable(obj) and not hasattr(obj, "evaluate"):
            raise ValueError(f"model {where} is not callable")
        try:  # a property of the model's own: its error is the model's, in one line
            parameters = getattr(obj, "parameters", None)
        except Exception as exc:
            raise ValueError(f"model {where}: reading its `parameters` raised "
                             f"{type(exc).__name__}: {exc}") from None
        return cls(obj, name, ref, _check_parameters(where, parameters))

    def evaluate(self, point: Mapping[str, float]) -> Outcome:
        if hasattr(self.target, "evaluate"):
            return self.target.evaluate(dict(point))
        return Outcome.of_value(self.target(dict(point)))

    def __call__(self, point: Mapping[str, float]):
        return self.target(dict(point))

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

    def record(self) -> dict:
        """What the store records of the model: its name, and what it declares of itself
        (`units` of its parameters, `output` and `output_unit`, `accuracy`), which the
        report shows instead of anything of the trucks'."""
        declared = {key: getattr(self.target, key, None) for key in DECLARED}
        kinds = {"units": Mapping, "output": str, "output_unit": str, "accuracy": numbers.Real,
                 "max_wall_s": numbers.Real}
        declared = {k: dict(v) if k == "units" else v for k, v in declared.items()
                    if isinstance(v, kinds[k]) and not isinstance(v, bool)}
        return jsonable({"model": self.ref or self.name, **declared})

    def __reduce__(self):
        # Workers import the model by name (its module may hold what does not pickle).
        if self.ref is not None and self.name == self.ref:
            return _load, (self.ref,)
        return UserModel, (self.target, self.name, self.ref, self.parameters)


@functools.lru_cache(maxsize=None)
def _load(ref: str) -> UserModel:
    """Once per process: the model "MODULE:NAME" names."""
    return UserModel._of(_import(ref), ref, ref)


def as_user_model(model) -> "UserModel":
    """Any model behind the user-model protocol (a Truck is wrapped by its name)."""
    return model if isinstance(model, UserModel) else UserModel._of(model, model.name, None)


def resolve(spec, base=None, kinematics: str | None = None, options: dict | None = None):
    """A model object from a truck name, "MODULE:NAME", or an object (a model, or a callable
    with `parameters`). `base`, `kinematics`, `options` are the truck's."""
    if isinstance(spec, (Truck, UserModel)):
        return spec
    if isinstance(spec, str) and spec in TRUCKS:
        return Truck(spec, base, kinematics, options or {})
    if isinstance(spec, str):
        if ":" not in spec:
            raise ValueError(f"unknown model {spec!r}; choose from {', '.join(MODELS)} "
                             "or give MODULE:NAME")
        return UserModel.load(spec)
    return UserModel.wrap(spec)
