"""The plans of a study: what to run, nothing about how.

`Plan` is the OAT study of spec section 7: the models, their kinematics, the
parameters to vary (in plan order; default all of the model's, for the trucks
the 23 in the order of the paper's Table 2), the levels in percent of the base
value (default 1..200 % in 1 % steps), the base parameter set, and the settings
options passed to `compare.models.make_settings`. Level i of parameter p is
p_i = i/100 * p0, all other parameters at their base value; L = a + b follows a
and b inside the models.

`GlobalPlan` is a global study (Morris or Sobol', `compare.designs`) on the same
kinds of models: the parameters to vary, each uniformly between bounds (a range
in percent of its base value, or absolute bounds), the design's size and seed.

Both hold their models as names (`models`) and objects (`model(name)`); a model
is given as a truck name, "MODULE:NAME", or a model object (`compare.models`).
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property

from firetruck_core.parameters import GROUPS as TRUCK_GROUPS
from firetruck_core.parameters import NAMES, ParameterSet, nominal

from compare import store
from compare.analysis import designs
from compare.analysis import problem
from compare.analysis import methods
from compare.analysis.designs import MAX_LEVEL_PCT
from compare.analysis.problem import ArgumentError
from compare.engine import models, user_models
from firetruck_core.jsonio import jsonable

SINE_ROAD_PARAMS = ("A", "lambda")  # parameters of the sine road, meaningless on any other
# The relative RMS error a study run needs: an error e per RMS moves an SI by at most about
# 200 e, so 1e-5 moves it by 0.002, fifty times below the smallest set threshold (0.1).
STUDY_ACCURACY = 1e-5
DEFAULT_LEVELS = tuple(range(1, 201))  # percent of nominal, the paper's 1..200 %
MODEL_CHOICES = {**{m: (m,) for m in models.MODELS}, "both": models.MODELS}


def with_study_accuracy(model_names, options: dict) -> dict:
    """`options` with accuracy = STUDY_ACCURACY unless given (where every model is a truck
    that takes it)."""
    if options.get("accuracy") is None and all(
            isinstance(m, str) and m in models.TRUCKS and "accuracy" in models.option_names(m)
            for m in model_names):
        return {**options, "accuracy": STUDY_ACCURACY}
    return options


def default_params(road=None) -> tuple[str, ...]:
    """All 23 parameters in Table 2 order; without A and lambda on a road that is not the sine."""
    if road is None or road.uses_sine_parameters:
        return NAMES
    return tuple(n for n in NAMES if n not in SINE_ROAD_PARAMS)


def parse_levels(text: str) -> tuple[int, ...]:
    """'START:STOP:STEP' in whole percent, STOP always included as the last level.

    '1:200:1' -> 1, 2, ..., 200; '1:10:4' -> 1, 5, 9, 10 (the last step is then shorter;
    each SI is divided by its own step, so it keeps its meaning).
    """
    parts = text.split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        start, stop = int(parts[0]), int(parts[1])
        step = int(parts[2]) if len(parts) == 3 else 1
    except ValueError:
        raise ValueError(f"levels {text!r}: expected START:STOP[:STEP] in whole percent, "
                         "e.g. 1:200:1") from None
    if start < 1 or stop < start or step < 1 or stop > MAX_LEVEL_PCT:
        raise ValueError(f"levels {text!r}: need 1 <= START <= STOP <= {MAX_LEVEL_PCT} "
                         "and STEP >= 1")
    levels = tuple(range(start, stop + 1, step))
    if levels[-1] != stop:
        levels += (stop,)
    if len(levels) < 2:
        raise ValueError(f"levels {text!r}: need at least two levels for one SI step")
    return levels


def check_param_names(names, known=NAMES, model: str | None = None) -> tuple[str, ...]:
    """The names as a tuple, or ArgumentError (params) naming an unknown or repeated one."""
    if isinstance(names, str):
        raise ArgumentError("params", f"a string; give a sequence of names, e.g. [{names!r}]",
                            names)
    try:
        names = tuple(names)
    except TypeError:
        raise ArgumentError("params", "not a sequence of parameter names", names) from None
    if not names:
        raise ArgumentError("params", "give at least one parameter name")
    for n in names:
        if n not in known:
            of = f" of model {model!r}" if model else ""
            raise ArgumentError("params", f"unknown parameter {n!r}{of}; known parameters: "
                                          f"{', '.join(known)}")
        if names.count(n) > 1:
            raise ArgumentError("params", f"parameter {n!r} is listed twice")
    return names


def check_levels(levels) -> tuple[int, ...]:
    """Levels as a tuple of whole percents (Python's ints and numpy's), two or more,
    increasing, in 1..MAX_LEVEL_PCT; ArgumentError (levels) otherwise. 50.0, 50.5 and True
    are not whole percents: a float level would be recorded as one, and refused on reading."""
    if isinstance(levels, str):
        return parse_levels(levels)
    try:
        given = list(levels)
    except TypeError:
        raise ArgumentError("levels", "not a sequence of whole percents (e.g. "
                                      "range(10, 201, 10))", levels) from None
    for x in given:
        if isinstance(x, bool) or not isinstance(x, numbers.Integral):
            raise ArgumentError("levels", f"{x!r} is not a whole percent (give ints, e.g. "
                                          "range(10, 201, 10))")
    out = tuple(int(x) for x in given)
    if len(out) < 2 or list(out) != sorted(set(out)) or out[0] < 1 or out[-1] > MAX_LEVEL_PCT:
        raise ArgumentError("levels", "need two or more increasing whole percents in "
                                      f"1..{MAX_LEVEL_PCT}")
    return out


def parse_param_names(text: str, known=NAMES, model: str | None = None) -> tuple[str, ...]:
    """'k_rs,s_rs' -> ('k_rs', 's_rs'), checked against the model's parameter names."""
    return check_param_names((n.strip() for n in text.split(",") if n.strip()), known, model)


def model_names(spec) -> tuple:
    """A study's models from 'analytic', 'mbs', 'both', 'MODULE:NAME', a comma-separated
    list of those ('analytic,mypkg.ode:model'; the first is the reference), or a sequence
    of names and model objects (one object alone is one model).

    Parameters
    ----------
    spec : str, model object or sequence
        The models as given.

    Returns
    -------
    tuple
        Truck names, "MODULE:NAME" strings and model objects, in order.

    Example
    -------
    >>> model_names("both,tests.m:f")
    ('analytic', 'mbs', 'tests.m:f')
    """
    if isinstance(spec, str):
        parts = [s.strip() for s in spec.split(",")]
        if len(parts) > 1:
            if not all(parts):
                raise ValueError(f"model {spec!r}: an empty name in the list")
            return tuple(m for part in parts for m in model_names(part))
        if spec in MODEL_CHOICES:
            return MODEL_CHOICES[spec]
        if ":" not in spec:
            raise ValueError(f"model {spec!r}: choose from {', '.join(MODEL_CHOICES)} or give "
                             "MODULE:NAME (or a comma-separated list of those)")
        return (spec,)
    if isinstance(spec, Sequence):
        return tuple(spec)
    return (spec,)


class _Models:
    """What OAT and global plans share: their models, base point, kinematics and options.

    `models` may hold truck names, "MODULE:NAME" strings and model objects; after
    construction it holds their names, and `model(name)` gives the model objects.
    The trucks share the 23 parameters (base: a ParameterSet, nominal by default);
    the plan's kinematics and options go to the trucks given by name, and a
    `models.Truck` object keeps its own (so that one truck of a study can have
    options the other also has a field for). A user's model has its own
    parameters (base: its `parameters`, `base` as changes to them), and shares a
    study only with models of the same parameters.
    """

    def _resolve_models(self) -> None:
        specs = tuple(self.models)
        if not specs:
            raise ValueError("a study needs one or more models")
        names, objects = [], {}
        for spec in specs:
            truck = isinstance(spec, str) and spec in models.TRUCKS
            obj = None if truck else user_models.resolve(spec)  # trucks: built in model()
            name = spec if truck else obj.name
            if name in names:
                raise ValueError(f"model {name!r} is given twice; need distinct models")
            names.append(name)
            objects[name] = obj
        object.__setattr__(self, "models", tuple(names))
        object.__setattr__(self, "_objects", objects)
        object.__setattr__(self, "options",
                           {k: v for k, v in self.options.items() if v is not None})
        users = [o for o in objects.values() if isinstance(o, user_models.UserModel)]
        if users:
            self._user_base(users)
            return
        given = [o for o in objects.values() if o is not None]  # Truck objects
        base = self.base
        if base is None:
            base = ParameterSet(given[0].parameters) if given else nominal()
        for truck in given:
            if truck.parameters != base.to_dict():
                raise ValueError(f"model {truck.name!r} has another base parameter set than "
                                 "the study's: give all trucks of a study the same base")
        object.__setattr__(self, "base", base)
        # An option or kinematics goes to the models it belongs to; one that belongs to
        # none of the plan's models is an error (a single model: the model's own message).
        if len(names) > 1:
            for option in self.options:
                takers = [m for m in self.models if option in models.option_names(m)]
                if not takers:
                    raise ValueError(f"option {option!r} is not an option of any model of the "
                                     f"plan ({', '.join(self.models)})")
                if option in models.MODEL_DEFINING and len(takers) < len(self.models):
                    raise ValueError(f"option {option!r} changes what is simulated, and model "
                                     f"{', '.join(m for m in self.models if m not in takers)} "
                                     "does not offer it")
            if self.kinematics and not any(self.kinematics in models.KINEMATICS[m]
                                           for m in names):
                raise ValueError(f"kinematics {self.kinematics!r} is not available for any "
                                 f"model of the plan ({', '.join(names)})")

    def _user_base(self, users) -> None:
        parameters = users[0].parameters
        if len(users) != len(self.models):
            raise ValueError(f"models {', '.join(self.models)}: a model of yours shares a "
                             "study only with models of the same parameters, not with the "
                             "trucks")
        for u in users[1:]:
            lacks = [p for p in parameters if p not in u.parameters]
            extra = [p for p in u.parameters if p not in parameters]
            if lacks or extra:
                which = (f"model {u.name!r} lacks parameter {lacks[0]!r} of {users[0].name!r}"
                         if lacks else f"model {u.name!r} has parameter {extra[0]!r}, which "
                         f"{users[0].name!r} lacks")
                raise ValueError(f"{which}: the models of one study must have the same "
                                 "parameters")
        if self.kinematics or self.options:
            given = ", ".join(["kinematics"] * bool(self.kinematics) + sorted(self.options))
            raise ValueError(f"model {self.models[0]!r} takes no {given}: kinematics and model "
                             f"options are the trucks' ({', '.join(models.MODELS)})")
        base = dict(parameters)
        for name, value in dict(self.base or {}).items():
            base[name] = users[0].validate(name, value)
        object.__setattr__(self, "base", base)

    def model(self, name: str):
        """The model object of `name` (a truck is built with the plan's base and options)."""
        if self._objects[name] is None:
            self._objects[name] = models.Truck(name, self.base, self.kinematics_of(name),
                                               self.options_of(name))
        return self._objects[name]

    @property
    def known_params(self) -> tuple[str, ...]:
        """The parameters of the plan's models, in their order."""
        return tuple(self.base)

    def _check_params(self) -> None:
        """The parameters to vary: given, or all (on a road other than the sine, all but the
        sine's A and lambda, which mean nothing there)."""
        road = self.options.get("road")
        params = self.params
        if params is None:
            params = default_params(road) if self.models[0] in models.TRUCKS \
                else self.known_params
        user = None if self.models[0] in models.TRUCKS else self.models[0]
        object.__setattr__(self, "params", check_param_names(params, self.known_params, user))
        if road is not None and not road.uses_sine_parameters:
            for name in SINE_ROAD_PARAMS:
                if name in self.params:
                    raise ArgumentError("params", f"parameter {name!r} belongs to the sine road "
                                                  f"and means nothing on road {road.text()!r}; "
                                                  "leave it out")

    def validate(self, name: str, value) -> float:
        """The value checked against the parameter's allowed range (the models')."""
        return self.model(self.models[0]).validate(name, value)

    def kinematics_of(self, model: str) -> str:
        """A model object's own kinematics ("" for a user's model: it has none); for a truck
        given by name, the plan's kinematics where it offers it (always, for a one-model
        plan)."""
        if self._objects[model] is not None:
            return self._objects[model].kinematics
        offered = models.KINEMATICS[model]
        if self.kinematics and (self.kinematics in offered or len(self.models) == 1):
            return self.kinematics
        return offered[0]

    def options_of(self, model: str) -> dict:
        """The options this model takes: a model object's own; for a truck given by name the
        plan's (all of them for a one-model plan: errors name the rest)."""
        if self._objects[model] is not None:
            return dict(getattr(self._objects[model], "options", ()))
        return self.options if len(self.models) == 1 else models.own_options(model, self.options)

    def settings(self, model: str):
        """The truck's Settings for this plan (raises ValueError on options it rejects)."""
        return models.make_settings(model, self.kinematics_of(model), **self.options_of(model))

    def max_wall_s(self) -> list[float]:
        """The per-run wall budgets of the plan's models (those that have one)."""
        budgets = [self.model(m).max_wall_s for m in self.models]
        return [b for b in budgets if b is not None]

    def _models_record(self) -> dict:
        """The parameter set and each model's settings, for the provenance."""
        if isinstance(self.base, ParameterSet):
            pset = {"name": self.base.name, "citation": self.base.citation,
                    "values": self.base.to_dict()}
        else:
            pset = {"name": f"parameters of {self.models[0]}", "citation": "",
                    "values": dict(self.base)}
        return {"parameter_set": pset,
                "settings": {m: self.model(m).record() for m in self.models}}


@dataclass(frozen=True)
class Plan(_Models):
    models: tuple = ("analytic",)
    params: tuple[str, ...] | None = None  # None: all of the models' parameters
    levels: tuple[int, ...] = DEFAULT_LEVELS
    base: ParameterSet | Mapping[str, float] | None = None  # None: nominal
    kinematics: str | None = None  # None: each model's default (models.KINEMATICS)
    options: dict = field(default_factory=dict)  # for models.make_settings; None = default

    def __post_init__(self):
        object.__setattr__(self, "levels", check_levels(self.levels))
        self._resolve_models()
        self._check_params()
        self.design.check_base(self.base)  # a base of 0 has no levels in percent of it
        for p in self.params:  # e.g. a huge base value whose top level overflows to inf
            try:
                self.validate(p, self.value(p, self.levels[-1]))
            except ValueError as exc:
                raise ValueError(f"{exc}, at level {self.levels[-1]} % of the base value "
                                 f"{self.base[p]:g}") from None

    @property
    def design(self) -> designs.OAT:
        return designs.OAT(self.params, tuple(self.levels))

    def value(self, param: str, level_pct: int) -> float:
        return designs.level_value(self.base[param], level_pct)

    def samples(self) -> list[designs.Sample]:
        return self.design.samples(dict(self.base))

    def n_runs(self) -> int:
        return len(self.models) * len(self.params) * len(self.levels)

    def record(self) -> dict:
        """What identifies the sweep: a store holding a different record is refused."""
        return {
            "plan": {"models": list(self.models), "params": list(self.params),
                     "levels": list(self.levels),
                     "kinematics": {m: self.kinematics_of(m) for m in self.models},
                     "options": jsonable(self.options)},
            **self._models_record(),
        }


@dataclass(frozen=True)
class GlobalPlan(_Models):
    """A global study: `method` "morris" (`trajectories`, default 20), "sobol" (`n`, Sobol's
    N, default 64), "fast" (eFAST's N per parameter, default 129), "delta" or "pawn" (N
    Latin hypercube samples, default 512) on the models, varying `params` (default all)
    uniformly within `range_pct` percent of their base values, or within `bounds`
    (absolute, per parameter) where given; `groups` (Morris, Sobol'): None, "truck" (the
    trucks' natural groups, `firetruck_core.parameters.GROUPS`), a mapping group ->
    parameters (a parameter in none is a group of its own) or SALib's list of a group per
    parameter."""

    method: str = "morris"
    models: tuple = ("analytic",)
    params: tuple[str, ...] | None = None
    range_pct: tuple[float, float] = problem.DEFAULT_RANGE
    bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    trajectories: int | None = None  # Morris'
    n: int | None = None  # the N of the others
    seed: int = 0
    base: ParameterSet | Mapping[str, float] | None = None
    kinematics: str | None = None
    options: dict = field(default_factory=dict)
    groups: object = None

    DEFAULT_TRAJECTORIES, DEFAULT_SAMPLES = 20, 64
    DEFAULT_SIZES = {"morris": 20, "sobol": 64, "fast": 129, "delta": 512, "pawn": 512}

    def __post_init__(self):
        if self.method not in methods.METHODS:
            raise ArgumentError("method", f"choose from {', '.join(methods.METHODS)}",
                                self.method)
        if self.method == "morris" and self.n is not None:
            raise ArgumentError("samples", "is the N of sobol, fast, delta and pawn; Morris "
                                           "takes trajectories")
        if self.method != "morris" and self.trajectories is not None:
            raise ArgumentError("trajectories", f"is Morris'; "
                                                f"{methods.METHOD_NAMES[self.method]} takes "
                                                "samples")
        self._resolve_models()
        self._check_params()
        self.design  # bad ranges, sizes, groups and seeds fail here
        store.GlobalTable(self.record())  # a parameter named as a column of the table fails

    def _groups(self):
        """The groups as given, "truck" resolved (to the groups of the parameters varied)."""
        if not (isinstance(self.groups, str) and self.groups == "truck"):
            return self.groups
        if self.models[0] not in models.TRUCKS:
            raise ArgumentError("groups", "the trucks' groups; a model of yours gets its groups "
                                          "as a mapping NAME -> parameters", "truck")
        out = {g: [p for p in members if p in self.params]
               for g, members in TRUCK_GROUPS.items()}
        return {g: members for g, members in out.items() if members}

    @cached_property
    def design(self) -> designs.Morris | designs.Sobol:
        varied = problem.Problem.from_ranges(self.params, self.base, self.range_pct,
                                             self.bounds, self.validate, self._groups())
        size = self.DEFAULT_SIZES[self.method]
        if self.method == "morris":
            return designs.Morris(varied, self.trajectories or size, seed=self.seed)
        return methods.METHODS[self.method](varied, self.n or size, self.seed)

    def samples(self) -> list[designs.Sample]:
        return self.design.samples(dict(self.base))

    def n_runs(self) -> int:
        return len(self.models) * self.design.size()

    def record(self) -> dict:
        """What identifies the study: a store holding a different record is refused."""
        return {
            "design": self.design.record(),
            "plan": {"models": list(self.models), "params": list(self.params),
                     "kinematics": {m: self.kinematics_of(m) for m in self.models},
                     "options": jsonable(self.options)},
            **self._models_record(),
        }
