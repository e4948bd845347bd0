"""The study record (provenance.json): the one place that knows its keys.

A record says what a store's rows are: the plan (models, parameters, levels or a global
design), the parameter set, each model's settings, versions, sessions. `is_global` is the
one test of whether a study is a global design; `Study` a typed view for readers.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from firetruck_core.constants import TRUCK_MODELS
from firetruck_core.files import read_regular_file, decode_text
from firetruck_core.parameters import NAMES, ParameterSet, validate_value


from compare.analysis import methods
from compare.analysis.designs import MAX_LEVEL_PCT, level_value

from .errors import StoreError

PROVENANCE = "provenance.json"
# Format 4 (the newest): the columns are the outputs the models declare (the record's
# `outputs`: name -> unit and whether it is never negative), and nothing else; the name
# names the tool (compare), not the truck. Formats 1-3 are read, resumed and grown as they
# are (see tables.accepted_digests).
FORMAT = "compare oat store 4"
GLOBAL_FORMAT = "compare global sensitivity store 4"
FORMAT_3 = "firetruck-oat sweep store 3"
FORMAT_2 = "firetruck-oat sweep store 2"
FORMAT_1 = "firetruck-oat sweep store 1"
# A global store of format 3 has the metric columns, and a design that grows (Morris'
# trajectories, Sobol's base samples) keeps its rows' checks as it grows: its identity
# leaves the size out. Format 2 (the metric columns; the size in the identity) and 1 (rms
# only) are read, resumed and grown as they are (see tables.accepted_digests).
GLOBAL_FORMAT_3 = "firetruck global sensitivity store 3"
GLOBAL_FORMAT_2 = "firetruck global sensitivity store 2"
GLOBAL_FORMAT_1 = "firetruck global sensitivity store 1"
OAT_FORMATS = (FORMAT, FORMAT_3, FORMAT_2, FORMAT_1)
GLOBAL_FORMATS = (GLOBAL_FORMAT, GLOBAL_FORMAT_3, GLOBAL_FORMAT_2, GLOBAL_FORMAT_1)
NEWEST = (FORMAT, GLOBAL_FORMAT)  # the formats whose record holds `outputs`


def is_global(record: dict) -> bool:
    """Whether a study record (a plan's or a store's) is a global design's (Morris, Sobol'),
    not an OAT sweep's."""
    return "design" in record


@dataclass(frozen=True)
class Study:
    """A typed view of a study record, for readers of a store.

    Parameters
    ----------
    record : dict
        A validated provenance record (`read_provenance`) or a plan's record.

    Example
    -------
    >>> Study({"plan": {"models": ["analytic"], "params": ["m"], "levels": [50, 100]}}).is_global
    False
    """

    record: dict

    @property
    def is_global(self) -> bool:
        """A global design's study (Morris, Sobol'), not an OAT sweep."""
        return is_global(self.record)

    @property
    def models(self) -> list[str]:
        """The models, the reference first."""
        return list(self.record["plan"]["models"])

    @property
    def params(self) -> list[str]:
        """The parameters varied, in plan order."""
        return list(self.record["plan"]["params"])

    @property
    def method(self) -> str:
        """"oat", or the global design's method ("morris", "sobol")."""
        return self.record["design"]["method"] if self.is_global else "oat"

    @property
    def trucks(self) -> bool:
        """Whether every model's parameter set is the trucks' (their metrics and the paper
        apply): `truck_parameters`."""
        return all(truck_parameters(self.record, m) for m in self.models)


def truck_parameters(record: dict, model: str) -> bool:
    """Whether `model`'s parameter set is the trucks' 23, as its record in the store says
    (``settings[model]["truck_parameters"]``, written by the model object's `record()`); a
    store written before the records said so (formats 1-3, and format 4 before it): whether
    the model is named as a truck.

    Example
    -------
    >>> truck_parameters({"settings": {"mine:m": {"truck_parameters": False}}}, "mine:m")
    False
    >>> truck_parameters({"settings": {"analytic": {}}}, "analytic")
    True
    """
    settings = record.get("settings")
    said = settings.get(model) if isinstance(settings, dict) else None
    if isinstance(said, dict) and isinstance(said.get("truck_parameters"), bool):
        return said["truck_parameters"]
    return model in TRUCK_MODELS


def name_problem(name) -> str | None:
    """Why `name` cannot name a parameter in a store, in words (None: it can).

    A parameter's name is a cell (OAT: `param`) or a column (a global design's), one line of
    CSV whose cells are written on one line with their blanks collapsed (`tables._cell`), so a line
    break, a control character or a run of blanks would not read back as written; the
    command line separates names by commas (`--params`) and a name from its value by `=`
    (`--set`, `--bounds`).
    """
    if not isinstance(name, str):
        return f"is {type(name).__name__}, not a string"
    if not name:
        return "is empty"
    if not name.isprintable():
        return "holds a line break, a tab or another control character"
    if name != " ".join(name.split()):
        return "has blanks at an end or several in a row"
    for c, what in ((",", "a comma"), ("=", "an equals sign")):
        if c in name:
            return f"holds {what}, which separates names and values on the command line"
    return None


def _read_store_file(path: Path) -> str:
    """A store file's text (exactly as this tool writes it: UTF-8, no byte-order mark)."""
    try:
        data = read_regular_file(path)
        if data.startswith(b"\xef\xbb\xbf"):
            raise ValueError(f"{str(path)!r} begins with a byte-order mark (this tool writes none)")
        return decode_text(data, path)
    except ValueError as exc:
        raise StoreError(str(exc)) from None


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
    global_design = data["format"] in GLOBAL_FORMATS
    plan = _validate_shape(data, path, global_design)
    values = _validate_parameter_set(data, path, plan)
    if global_design:
        _validate_design(path, data, plan, values)
    elif all(truck_parameters(data, m) for m in plan["models"]):
        _validate_truck_plan(path, plan, values)
    elif list(plan["levels"]) != sorted(set(plan["levels"])) or len(plan["levels"]) < 2:
        raise StoreError(f"{path}: plan.levels must be two or more increasing whole percents")
    _validate_models(data, path, plan)
    if data["format"] in NEWEST:
        _validate_outputs(data, path)
    sessions = _expect(path, "sessions", data["sessions"], (list,), "a list")
    for s in sessions:
        _expect(path, "a session", s, (dict,), "an object")
    _expect(path, "created", data["created"], (str,), "a string")
    _expect(path, "git_revision", data["git_revision"], (str, type(None)), "a string or null")
    return data


def _validate_outputs(data: dict, path: Path) -> None:
    """The outputs of a store of format 4: one or more, each named as a column can be, with
    its unit (a string) and whether it is never negative."""
    outputs = _expect(path, "outputs", data.get("outputs"), (dict,), "an object")
    if not outputs:
        raise StoreError(f"{path}: outputs is empty (a study has one output or more)")
    for name, info in outputs.items():
        problem = name_problem(name)
        if problem:
            raise StoreError(f"{path}: the output name {name!r} {problem}")
        _expect(path, f"outputs.{name}", info, (dict,), "an object")
        _expect(path, f"outputs.{name}.unit", info.get("unit"), (str,), "a string")
        _expect(path, f"outputs.{name}.nonnegative", info.get("nonnegative"), (bool,),
                "a boolean")


def _validate_shape(data: dict, path: Path, global_design: bool) -> dict:
    """The keys every record has, and the plan's lists with items of their types; the plan."""
    for key in ("plan", "parameter_set", "settings", "sessions", "created", "git_revision",
                *(("design",) if global_design else ())):
        if key not in data:
            raise StoreError(f"{path}: the key {key!r} is missing")
    plan = _expect(path, "plan", data["plan"], (dict,), "an object")
    for key in ("models", "params", "kinematics", *(() if global_design else ("levels",))):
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
    return plan


def _validate_parameter_set(data: dict, path: Path, plan: dict) -> dict:
    """The parameter set (name, citation, values: the trucks' 23, or a user model's numbers)
    of one kind of models; its values."""
    pset = _expect(path, "parameter_set", data["parameter_set"], (dict,), "an object")
    values = _expect(path, "parameter_set.values", pset.get("values"), (dict,), "an object")
    for key in ("name", "citation"):
        _expect(path, f"parameter_set.{key}", pset.get(key), (str,), "a string")
    trucks = [truck_parameters(data, m) for m in plan["models"]]
    if not plan["models"] or (any(trucks) and not all(trucks)):
        raise StoreError(f"{path}: plan.models must be one or more trucks "
                         f"({', '.join(TRUCK_MODELS)}) or models of one kind of yours")
    if all(trucks):
        _validate_truck_values(path, values)
    else:
        _validate_user_values(path, plan, values)
    return values


def _validate_models(data: dict, path: Path, plan: dict) -> None:
    """Each model's kinematics (one it offers) and settings (an object)."""
    kinematics = _expect(path, "plan.kinematics", plan["kinematics"], (dict,), "an object")
    settings = _expect(path, "settings", data["settings"], (dict,), "an object")
    for m in plan["models"]:
        if isinstance(settings.get(m), dict) and "truck_parameters" in settings[m]:
            _expect(path, f"settings.{m}.truck_parameters", settings[m]["truck_parameters"],
                    (bool,), "a boolean")
        # the kinematics a model offers are not in its record: the trucks' by name (a
        # user's model has none)
        offered = TRUCK_MODELS.get(m, ("",))
        if kinematics.get(m) not in offered:
            raise StoreError(f"{path}: plan.kinematics of {m!r} is {kinematics.get(m)!r}, "
                             f"expected one of {', '.join(map(repr, offered))}")
        _expect(path, f"settings.{m}", settings.get(m), (dict,), "an object")
    if set(kinematics) != set(plan["models"]):
        raise StoreError(f"{path}: plan.kinematics names other models than plan.models")


def _validate_truck_values(path: Path, values: dict) -> None:
    unknown = sorted(set(values) - set(NAMES))
    if unknown:
        raise StoreError(f"{path}: parameter_set.values has an unknown parameter {unknown[0]!r}")
    missing = [n for n in NAMES if n not in values]
    if missing:
        raise StoreError(f"{path}: parameter_set.values is missing {', '.join(missing)}")


def _validate_truck_plan(path: Path, plan: dict, values: dict) -> None:
    """An OAT plan of the trucks: known, distinct parameters, two or more increasing levels,
    every value of the plan in its parameter's range."""
    try:
        ParameterSet(values)
        params, levels = plan["params"], plan["levels"]
        if not params or len(set(params)) != len(params):
            raise ValueError("plan.params must be one or more distinct parameters")
        unknown = [p for p in params if p not in NAMES]
        if unknown:
            raise ValueError(f"unknown parameter {unknown[0]!r}")
        if len(levels) < 2 or list(levels) != sorted(set(levels)):
            raise ValueError("levels must be two or more increasing whole percents")
        for p in params:
            validate_value(p, level_value(values[p], levels[-1]))
    except ValueError as exc:
        raise StoreError(f"{path}: the plan is not valid: {exc}") from None


def _validate_user_values(path: Path, plan: dict, values: dict) -> None:
    """A user's model is not imported to read its store: its values are checked as numbers,
    its parameters' names as names a store can hold (`name_problem`)."""
    for name, value in values.items():
        problem = name_problem(name)
        if problem:
            raise StoreError(f"{path}: parameter_set.values has a parameter name {name!r} "
                             f"that {problem}")
        _expect(path, f"parameter_set.values.{name}", value, (int, float), "a number")
        if not math.isfinite(value):
            raise StoreError(f"{path}: parameter_set.values.{name} is not finite")
    unknown = [p for p in plan["params"] if p not in values]
    if unknown:
        raise StoreError(f"{path}: plan.params has {unknown[0]!r}, which has no base value")


def _validate_design(path: Path, data: dict, plan: dict, values: dict) -> None:
    design = data["design"]
    _expect(path, "design", design, (dict,), "an object")
    try:
        methods.from_record(design)
    except (ValueError, KeyError, TypeError) as exc:
        raise StoreError(f"{path}: the design is not valid ({type(exc).__name__}: "
                         f"{exc})") from None
    if design["params"] != plan["params"]:
        raise StoreError(f"{path}: design.params and plan.params differ")
    unknown = [p for p in plan["params"] if p not in values]
    if unknown:
        raise StoreError(f"{path}: design.params has {unknown[0]!r}, which has no base value")
    grown = _expect(path, "grown", data.get("grown", []), (list,), "a list")
    for g in grown:
        _expect(path, "an item of grown", g, (dict,), "an object")
        for key in ("from", "to"):
            _expect(path, f"grown.{key}", g.get(key), (int,), "a whole number")
        if g.get("key") != methods.METHODS[design["method"]].SIZE_KEY:
            raise StoreError(f"{path}: grown.key is {g.get('key')!r}, not the design's size")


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
