"""The sweep plan of the OAT study (spec section 7): what to run, nothing about how.

A plan is: the models, their kinematics, the parameters to vary (in plan order;
default all 23 in the order of the paper's Table 2), the levels in percent of
the base value (default 1..200 % in 1 % steps), the base parameter set, and the
settings options passed to `compare.models.make_settings`. Level i of parameter
p is p_i = i/100 * p0, all other parameters at their base value; L = a + b
follows a and b inside the models.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field

from firetruck_core.parameters import NAMES, ParameterSet, nominal, validate_value

from . import models

SINE_ROAD_PARAMS = ("A", "lambda")  # parameters of the sine road, meaningless on any other
# The relative RMS error a study run needs: an error e per RMS moves an SI by at most about
# 200 e, so 1e-5 moves it by 0.002, fifty times below the smallest set threshold (0.1).
STUDY_ACCURACY = 1e-5
DEFAULT_LEVELS = tuple(range(1, 201))  # percent of nominal, the paper's 1..200 %
MAX_LEVEL_PCT = 100_000  # 1000 x the base value: beyond any study, and keeps plans finite
MODEL_CHOICES = {"analytic": ("analytic",), "mbs": ("mbs",), "both": ("analytic", "mbs")}


def with_study_accuracy(model_names, options: dict) -> dict:
    """`options` with accuracy = STUDY_ACCURACY unless given (where every model takes it)."""
    if options.get("accuracy") is None and all("accuracy" in models.option_names(m)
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


def level_value(base_value: float, level_pct: int) -> float:
    """p_i = i/100 * p0 (spec section 7): the one place this formula lives."""
    return level_pct / 100 * base_value


def check_param_names(names) -> tuple[str, ...]:
    """The names as a tuple, or ValueError naming an unknown or repeated one."""
    names = tuple(names)
    if not names:
        raise ValueError("--params needs at least one parameter name")
    for n in names:
        if n not in NAMES:
            raise ValueError(f"unknown parameter {n!r}; known parameters: {', '.join(NAMES)}")
        if names.count(n) > 1:
            raise ValueError(f"parameter {n!r} is listed twice in --params")
    return names


def parse_param_names(text: str) -> tuple[str, ...]:
    """'k_rs,s_rs' -> ('k_rs', 's_rs'), checked against the spec's names."""
    return check_param_names(n.strip() for n in text.split(",") if n.strip())


def jsonable(value):
    """Settings options and records as plain JSON values (dataclasses as dicts)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = dataclasses.asdict(value)
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    return json.loads(json.dumps(value))


@dataclass(frozen=True)
class Plan:
    models: tuple[str, ...] = ("analytic",)
    params: tuple[str, ...] = NAMES
    levels: tuple[int, ...] = DEFAULT_LEVELS
    base: ParameterSet = field(default_factory=nominal)
    kinematics: str | None = None  # None: each model's default (models.KINEMATICS)
    options: dict = field(default_factory=dict)  # for models.make_settings; None = default

    def __post_init__(self):
        for m in self.models:
            if m not in models.MODELS:
                raise ValueError(f"unknown model {m!r}; choose from {', '.join(models.MODELS)}")
        if len(set(self.models)) != len(self.models) or not self.models:
            raise ValueError(f"models {self.models!r}: need one or more distinct models")
        check_param_names(self.params)
        road = self.options.get("road")
        if road is not None and not road.uses_sine_parameters:
            for name in SINE_ROAD_PARAMS:
                if name in self.params:
                    raise ValueError(f"parameter {name!r} belongs to the sine road and means "
                                     f"nothing on road {road.text()!r}; leave it out of --params")
        if len(self.levels) < 2 or list(self.levels) != sorted(set(self.levels)) \
                or self.levels[0] < 1 or self.levels[-1] > MAX_LEVEL_PCT:
            raise ValueError("levels must be two or more increasing whole percents "
                             f"in 1..{MAX_LEVEL_PCT}")
        for p in self.params:  # e.g. a huge base value whose top level overflows to inf
            try:
                validate_value(p, self.value(p, self.levels[-1]))
            except ValueError as exc:
                raise ValueError(f"{exc}, at level {self.levels[-1]} % of the base value "
                                 f"{self.base[p]:g}") from None
        object.__setattr__(self, "options",
                           {k: v for k, v in self.options.items() if v is not None})
        # An option or kinematics goes to the models it belongs to; one that belongs to
        # none of the plan's models is an error (a single model: the model's own message).
        if len(self.models) > 1:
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
                                           for m in self.models):
                raise ValueError(f"kinematics {self.kinematics!r} is not available for any "
                                 f"model of the plan ({', '.join(self.models)})")

    def kinematics_of(self, model: str) -> str:
        """The plan's kinematics where the model offers it (always, for a one-model plan)."""
        offered = models.KINEMATICS[model]
        if self.kinematics and (self.kinematics in offered or len(self.models) == 1):
            return self.kinematics
        return offered[0]

    def options_of(self, model: str) -> dict:
        """The options this model takes (all of them for a one-model plan: errors name the rest)."""
        return self.options if len(self.models) == 1 else models.own_options(model, self.options)

    def settings(self, model: str):
        """The model's Settings for this plan (raises ValueError on options it rejects)."""
        return models.make_settings(model, self.kinematics_of(model), **self.options_of(model))

    def value(self, param: str, level_pct: int) -> float:
        return level_value(self.base[param], level_pct)

    def n_runs(self) -> int:
        return len(self.models) * len(self.params) * len(self.levels)

    def record(self) -> dict:
        """What identifies the sweep: a store holding a different record is refused."""
        settings = {}
        for m in self.models:
            s = self.settings(m)
            solver = s.solver_record() if hasattr(s, "solver_record") else jsonable(s)
            settings[m] = jsonable({"kinematics": self.kinematics_of(m), **solver})
        return {
            "plan": {"models": list(self.models), "params": list(self.params),
                     "levels": list(self.levels),
                     "kinematics": {m: self.kinematics_of(m) for m in self.models},
                     "options": jsonable(self.options)},
            "parameter_set": {"name": self.base.name, "citation": self.base.citation,
                              "values": self.base.to_dict()},
            "settings": settings,
        }
