"""What the command line reads from its options: parameters, roads, directories, lists.

Every function turns option text into a value or raises UsageError naming the option and
what it allows; nothing here runs a model.
"""

from __future__ import annotations

import argparse
import math
import re

from firetruck_core.constants import MAX_STEPS_LIMIT
from firetruck_core.files import read_text
from firetruck_core.parameters import ParameterSet, nominal, validate_value
from firetruck_core.road import ISO8608_GD0, parse_road

from compare.cli import parsing

from compare.cli.exits import (EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED,  # noqa: F401
                               EXIT_OK, EXIT_STORE_WRITE)

MAX_PARAMETER_FILE_BYTES = 1 << 20  # a parameter set is a few hundred bytes


class UsageError(Exception):
    """Bad input from the command line: reported in one line, exit code 2."""


class Parser(argparse.ArgumentParser):
    """argparse's own errors as a UsageError: one line, exit 2, no traceback; a value that
    starts with a minus and a digit (`--range -50:150`, `--levels -5:10:1`) is a value, not
    an option (argparse takes only plain negative numbers so: no option of ours starts
    with a digit)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")


class Once(argparse.Action):
    """An option that may be given once: a second value (or its alias) is refused, not
    silently preferred (`--params a.toml --param-file b.toml`)."""

    def __call__(self, parser, namespace, values, option_string=None):
        if getattr(namespace, self.dest) is not None:
            raise UsageError(f"{option_string} {values}: a parameter file is already given "
                             f"({getattr(namespace, self.dest)}); give one")
        setattr(namespace, self.dest, values)


def split_assignment(text: str) -> tuple[str, str]:
    """'k_fs = 3e5' -> ('k_fs', ' 3e5'): the name without its blanks, the value as written."""
    name, sep, value = text.partition("=")
    name = name.strip(" \t")  # str.strip() would also drop control characters like \x1f
    if not sep or not name:
        raise UsageError(f"--set expects NAME=VALUE, got {text!r}")
    return name, value


def parse_assignment(text: str) -> tuple[str, float]:
    """'k_fs=3e5' -> ('k_fs', 300000.0), validated."""
    name, value = split_assignment(text)
    try:
        return name, validate_value(name, value)  # float() allows spaces around a number
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def load_parameter_file(path: str) -> ParameterSet:
    """FILE.toml over nominal: a regular UTF-8 file (a byte-order mark is accepted) of at
    most MAX_PARAMETER_FILE_BYTES; UsageError naming the file otherwise."""
    try:
        text = read_text(path, MAX_PARAMETER_FILE_BYTES)
    except ValueError as exc:
        raise UsageError(f"parameter file: {exc}") from None
    try:
        return ParameterSet.from_toml(text, base=nominal())
    except ValueError as exc:
        raise UsageError(f"parameter file {path!r}: {exc}") from None


def base_parameters(params_file: str | None, assignments: list[str]) -> ParameterSet:
    """The parameter set a command runs on: nominal, or FILE.toml over nominal, then --set."""
    base = load_parameter_file(params_file) if params_file is not None else nominal()
    changes: dict[str, float] = {}
    for text in assignments:
        name, value = parse_assignment(text)
        if name in changes:
            raise UsageError(f"parameter {name!r} is set twice with --set")
        changes[name] = value
    return base.replace(changes) if changes else base


def user_changes(assignments: list[str]) -> dict[str, str]:
    """--set NAME=VALUE for a user's model: the values as written (the model checks them)."""
    changes = {}
    for text in assignments:
        name, value = split_assignment(text)
        if name in changes:
            raise UsageError(f"parameter {name!r} is set twice with --set")
        changes[name] = value.strip(" \t")
    return changes


def step_budget(text: str) -> int:
    """--max-steps: a whole number in 1..MAX_STEPS_LIMIT."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not 1 <= n <= MAX_STEPS_LIMIT:
        raise argparse.ArgumentTypeError(f"{n} is out of range: need 1 <= N <= {MAX_STEPS_LIMIT:.0e}")
    return n


def road_option(args):
    """--road / --road-seed as a RoadSpec (None: neither given, the model's default sine)."""
    if args.road is None and args.road_seed is None:
        return None
    if args.road is not None and not args.road.strip():
        raise UsageError("--road is empty: give sine, iso8608:CLASS or csv:FILE")
    try:
        return parse_road(args.road or "sine", 0 if args.road_seed is None else args.road_seed)
    except ValueError as exc:
        raise UsageError(f"--road: {exc}") from None


def model_options(args) -> dict:
    """The model/solver options of the trucks on the command line, None for one not given.
    The one place the command line's options are gathered; the registry, where the models
    are resolved, leaves out those not given (compare.engine.trucks.given_options) and the
    model object (compare.engine.models.Truck) reads them."""
    return dict(gravity=args.gravity, rear_road=args.rear_road, rms_t_start=args.rms_t_start,
                road=road_option(args), accuracy=args.accuracy,
                linear_core=args.linear_core, method=args.solver_method, backend=args.backend,
                rtol=args.rtol, atol=args.atol, max_steps=args.max_steps,
                max_wall_s=args.max_wall_s)


def names(text: str | None) -> tuple[str, ...] | None:
    """--params as given (the plan checks the names against the model's parameters)."""
    return None if text is None else tuple(n.strip() for n in text.split(",") if n.strip())


def directory(text: str, option: str) -> str:
    """A directory or file argument: an empty one would silently mean the current directory."""
    if not text.strip():
        raise UsageError(f"{option} is empty: give a directory")
    return text


def hard_wall(args) -> float | None:
    """--hard-wall-s: finite and > 0, and only where runs can be killed (--jobs)."""
    if args.hard_wall_s is None:
        return None
    if not (math.isfinite(args.hard_wall_s) and args.hard_wall_s > 0):
        raise UsageError(f"--hard-wall-s {args.hard_wall_s!r}: must be finite and > 0 seconds")
    if args.executor is not None:
        raise UsageError("--hard-wall-s needs --jobs: Dask workers cannot be killed from the "
                         "sweep (--max-steps and --max-wall-s still stop a run)")
    return args.hard_wall_s


def speeds(text: str) -> tuple[int, ...]:
    """--speeds START:STOP:STEP in whole km/h, STOP included; each a valid v."""
    try:
        start, stop, step = (int(x) for x in text.split(":"))
        if step < 1 or stop < start:
            raise ValueError
    except ValueError:
        raise UsageError(f"--speeds {text!r}: expected START:STOP:STEP in whole km/h with "
                         "START <= STOP and STEP >= 1, e.g. 20:100:10") from None
    out = tuple(range(start, stop + 1, step))
    for v in out:
        try:
            validate_value("v", v)
        except ValueError as exc:
            raise UsageError(f"--speeds: {exc}") from None
    return out


def road_classes(text: str) -> str:
    """--classes: letters of the ISO 8608 classes A-H."""
    classes = text.upper()
    if not classes or any(c not in ISO8608_GD0 for c in classes):
        raise UsageError(f"--classes {text!r}: letters of the ISO 8608 classes A-H")
    return classes


def levels(text: str, option: str | None = None) -> tuple[int, ...]:
    """START:STOP:STEP in whole percent (parsing.parse_levels), as a UsageError (naming `option`
    where given)."""
    try:
        return parsing.parse_levels(text)
    except ValueError as exc:
        message = str(exc)
        if option is None and message.startswith("levels "):  # the option, as written
            message = "--" + message
        raise UsageError(f"{option}: {message}" if option else message) from None


def on_off(text: str) -> bool:
    """A gravity variant of calibrate: 'off' or 'on'."""
    if text.strip() not in ("off", "on"):
        raise ValueError(f"--gravity variants are 'off' and 'on', got {text!r}")
    return text.strip() == "on"


def rear_road(text: str) -> str:
    """A rear-road variant of calibrate."""
    if text.strip() not in ("as-written", "zero-before-delay"):
        raise ValueError(f"--rear-road variants are 'as-written' and 'zero-before-delay', "
                         f"got {text!r}")
    return text.strip()


def model_list(text: str) -> tuple:
    """--model as a tuple of models (a comma-separated list), or a UsageError naming it."""
    from compare import api  # (lazily: `python -m compare` loads the models after its signals)

    try:
        return api.model_names(text)
    except (ValueError, TypeError) as exc:
        raise UsageError(f"--model {str(exc).removeprefix('model ')}") from None


def flag_message(exc, option: str | None = None) -> str:
    """An argument's error (compare.errors.ArgumentError) in the command line's words: the
    option it comes from (default ``--ARGUMENT``), the value given, the problem.

    Example
    -------
    >>> from compare.errors import ArgumentError
    >>> flag_message(ArgumentError("seed", "need a whole number from 0 to 9", -1))
    '--seed -1: need a whole number from 0 to 9'
    """
    option = option or f"--{exc.argument}"
    value = f" {exc.value}" if exc.given else ""
    return f"{option}{value}: {exc.problem}"


def usage(call, *args, **kwargs):
    """`call(...)`, a ValueError or TypeError from it as a UsageError (exit 2, one line); an
    argument's error names its command-line option."""
    from compare import api

    try:
        return call(*args, **kwargs)
    except api.ArgumentError as exc:
        raise UsageError(flag_message(exc)) from None
    except (ValueError, TypeError) as exc:
        raise UsageError(str(exc)) from None


MAX_GROUPS_FILE_BYTES = 1 << 20


def groups(text: str | None):
    """--groups: None, "truck", a FILE.toml's [groups] table, or NAME=P,P;NAME=P (a mapping
    group -> parameters); UsageError naming the option or the file otherwise."""
    if text is None:
        return None
    if text.strip() == "truck":
        return "truck"
    if text.strip().endswith(".toml") and "=" not in text:
        try:
            content = read_text(text.strip(), MAX_GROUPS_FILE_BYTES)
            return parsing.groups_from_toml(content, text.strip())
        except ValueError as exc:
            raise UsageError(f"--groups: {exc}") from None
    try:
        return parsing.parse_groups(text)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def tolerances(texts: list[str]) -> dict[str, float]:
    """--tol RUNG=VALUE (repeatable) -> {rung: value}; the API checks rung names and ranges."""
    out = {}
    for text in texts:
        rung, sep, value = text.partition("=")
        rung = rung.strip()
        try:
            if not sep or not rung:
                raise ValueError
            out[rung] = float(value)
        except ValueError:
            raise UsageError(f"--tol {text!r}: expected RUNG=VALUE, e.g. agreement=1e-3") \
                from None
    return out


def percent_bounds(texts: list[str]) -> dict[str, tuple[float, float]]:
    """verify's --bounds NAME=LO:HI (percent of nominal) -> {name: (lo, hi)}."""
    from compare import api

    try:
        return parsing.parse_bounds(texts)
    except ValueError as exc:
        raise UsageError(str(exc).replace("e.g. k_rs=2e5:6e5", "e.g. k_s=80:120 (percent of "
                                          "nominal)")) from None
