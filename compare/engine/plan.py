"""The plans of a study: what to run, nothing about how.

`Plan` is the OAT study of spec section 7: the models, their kinematics, the
parameters to vary (in plan order; default all of the model's, for the trucks
the 23 in the order of the paper's Table 2), the levels in percent of the base
value (default 1..200 % in 1 % steps), the base parameter set, and the settings
options passed to `compare.engine.trucks.make_settings`. Level i of parameter p is
p_i = i/100 * p0, all other parameters at their base value; L = a + b follows a
and b inside the models.

`GlobalPlan` is a global study (Morris, Sobol', eFAST, delta or PAWN: `compare.analysis.designs`) on the same
kinds of models: the parameters to vary, each uniformly between bounds (a range
in percent of its base value, or absolute bounds), the design's size and seed.

Both hold their models as names (`models`) and objects (`model(name)`); a model
is given as a truck name, "MODULE:NAME", or a model object (`compare.engine.models`).
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

from firetruck_core.parameters import NAMES

from compare import store
from compare.analysis import designs
from compare.analysis import problem
from compare.analysis import methods
from compare.analysis.designs import MAX_LEVEL_PCT
from compare.errors import ArgumentError
from compare.engine import models
from firetruck_core.jsonio import jsonable

DEFAULT_LEVELS = tuple(range(1, 201))  # percent of nominal, the paper's 1..200 %
# (re-exported for the callers of the plan: they belong to the registry)
MODEL_CHOICES, STUDY_ACCURACY, model_names = (models.MODEL_CHOICES, models.STUDY_ACCURACY,
                                              models.model_names)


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
        raise ArgumentError("levels", "a string; give whole percents, e.g. range(10, 201, 10) "
                                      "(the command line reads START:STOP:STEP)", levels)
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


class _Models:
    """What OAT and global plans share: their model objects, base point and parameters.

    `models` may be given as truck names, "MODULE:NAME" strings and model objects; the
    plan resolves them once (`models.resolve_all`, with the base, kinematics and options)
    into model objects (`model(name)`), and holds their names in `models`. Everything the
    plan needs of a model is a member the model object answers (`default_params`,
    `validate`, `groups`, `max_wall_s`, `record`, `outputs`).
    """

    def _resolve_models(self) -> None:
        self.options = models.given_options(self.options)  # the record's: as resolved
        objects, base = models.resolve_all(self.models, self.base, self.kinematics,
                                           self.options)
        self.models = tuple(o.name for o in objects)
        self._objects = {o.name: o for o in objects}
        self.base = base
        _same_outputs(objects)

    def model(self, name: str):
        """The model object of `name`."""
        return self._objects[name]

    @property
    def reference(self):
        """The first model's object (the reference the others are compared with)."""
        return self._objects[self.models[0]]

    @property
    def outputs(self) -> dict[str, str]:
        """The outputs the plan's models declare, name -> unit (the first the default)."""
        return dict(self.reference.outputs)

    @property
    def known_params(self) -> tuple[str, ...]:
        """The parameters of the plan's models, in their order."""
        return tuple(self.base)

    def _check_params(self) -> None:
        """The parameters to vary: given, or the reference model's default ones."""
        params = self.reference.default_params() if self.params is None else self.params
        user = None if self.reference.kinematics else self.models[0]
        self.params = check_param_names(params, self.known_params, user)
        for m in self.models:
            if hasattr(self.model(m), "check_params"):
                self.model(m).check_params(self.params)

    def validate(self, name: str, value) -> float:
        """The value checked against the parameter's allowed range (the models')."""
        return self.reference.validate(name, value)

    def kinematics_of(self, model: str) -> str:
        """A model's kinematics ("" for a model without any)."""
        return getattr(self._objects[model], "kinematics", "")

    def options_of(self, model: str) -> dict:
        """The options the model object took (a model without options: none)."""
        return dict(getattr(self.model(model), "options", ()))

    def settings(self, model: str):
        """A truck's Settings in this plan (a model of yours has none: AttributeError)."""
        return self.model(model).settings()

    def max_wall_s(self) -> list[float]:
        """The per-run wall budgets of the plan's models (those that have one)."""
        budgets = [getattr(self.model(m), "max_wall_s", None) for m in self.models]
        return [b for b in budgets if b is not None]

    def _models_record(self) -> dict:
        """The parameter set, each model's settings and the outputs, for the provenance."""
        return {"parameter_set": self.reference.parameter_set_record(self.base),
                "settings": {m: self.model(m).record() for m in self.models},
                "outputs": output_record(self.reference)}


def output_record(model) -> dict:
    """What the store records of the outputs (`outputs`): name -> {unit, nonnegative}, in
    the model's order (the first is the default)."""
    nonnegative = set(getattr(model, "nonnegative", ()))
    return {name: {"unit": unit, "nonnegative": name in nonnegative}
            for name, unit in model.outputs.items()}


def _same_outputs(objects) -> None:
    """The models of one study declare the same outputs (each is compared with the
    reference's)."""
    ref = objects[0]
    for o in objects[1:]:
        if list(o.outputs) != list(ref.outputs):
            raise ValueError(f"model {o.name!r} declares the outputs "
                             f"{', '.join(o.outputs)}, and {ref.name!r} "
                             f"{', '.join(ref.outputs)}: the models of one study must "
                             "declare the same outputs")


@dataclass(eq=False)
class Plan(_Models):
    """An OAT study's plan: `models` (names, "MODULE:NAME", model objects), the `params` to
    vary, the `levels` in percent of the base value, the `base` point, the trucks'
    `kinematics` and `options`. Its fields are normalised once, when it is made (the models
    resolved into objects, the base point and parameters checked); it is not changed after
    (make another plan instead)."""

    models: tuple = ("analytic",)
    params: tuple[str, ...] | None = None  # None: all of the models' parameters
    levels: tuple[int, ...] = DEFAULT_LEVELS
    base: Mapping[str, float] | None = None  # None: nominal (a ParameterSet for trucks)
    kinematics: str | None = None  # None: each model's default (models.KINEMATICS)
    options: dict = field(default_factory=dict)  # for models.make_settings; None = default

    def __post_init__(self):
        self.levels = check_levels(self.levels)
        self._resolve_models()
        self._check_params()
        self.design.check_base(self.base)  # a base of 0 has no levels in percent of it
        store.table_of(self.record())  # an output named as another column of the table fails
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


def check_size_arguments(method: str, trajectories, samples) -> None:
    """ArgumentError for an unknown method, samples given to Morris or trajectories to the
    others (None: not given); the one check of the API's and the command line's.

    Parameters
    ----------
    method : str
    trajectories, samples : int or None

    Example
    -------
    >>> check_size_arguments("sobol", None, 64)
    """
    if method not in methods.METHODS:
        raise ArgumentError("method", f"choose from {', '.join(methods.METHODS)}", method)
    if method == "morris" and samples is not None:
        raise ArgumentError("samples", "is the N of sobol, fast, delta and pawn; Morris "
                                       "takes trajectories")
    if method != "morris" and trajectories is not None:
        raise ArgumentError("trajectories", f"is Morris'; {methods.METHOD_NAMES[method]} "
                                            "takes samples")


@dataclass(eq=False)
class GlobalPlan(_Models):
    """A global study: `method` "morris" (`trajectories`, default 20), "sobol" (`n`, Sobol's
    N, default 64), "fast" (eFAST's N per parameter, default 129), "delta" or "pawn" (N
    Latin hypercube samples, default 512) on the models, varying `params` (default all)
    uniformly within `range_pct` percent of their base values, or within `bounds`
    (absolute, per parameter) where given; `groups` (Morris, Sobol'): None, "truck" (the
    trucks' natural groups, `firetruck_core.parameters.GROUPS`), a mapping group ->
    parameters (a parameter in none is a group of its own) or SALib's list of a group per
    parameter. Normalised once when made, as `Plan` is."""

    method: str = "morris"
    models: tuple = ("analytic",)
    params: tuple[str, ...] | None = None
    range_pct: tuple[float, float] = problem.DEFAULT_RANGE
    bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    trajectories: int | None = None  # Morris'
    n: int | None = None  # the N of the others
    seed: int = 0
    base: Mapping[str, float] | None = None
    kinematics: str | None = None
    options: dict = field(default_factory=dict)
    groups: object = None

    # The default size of each method's design (Morris' trajectories, the others' N): the
    # one place they are written.
    DEFAULT_SIZES = {"morris": 20, "sobol": 64, "fast": 129, "delta": 512, "pawn": 512}
    DEFAULT_TRAJECTORIES, DEFAULT_SAMPLES = DEFAULT_SIZES["morris"], DEFAULT_SIZES["sobol"]

    def __post_init__(self):
        check_size_arguments(self.method, self.trajectories, self.n)
        self._resolve_models()
        self._check_params()
        self.design  # bad ranges, sizes, groups and seeds fail here
        store.GlobalTable(self.record())  # a parameter named as a column of the table fails

    def _groups(self):
        """The groups as given, "truck" resolved (to the groups of the parameters varied)."""
        if not (isinstance(self.groups, str) and self.groups == "truck"):
            return self.groups
        natural = self.reference.groups
        if not natural:
            raise ArgumentError("groups", "the trucks' groups; a model of yours gets its groups "
                                          "as a mapping NAME -> parameters", "truck")
        out = {g: [p for p in members if p in self.params]
               for g, members in natural.items()}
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
