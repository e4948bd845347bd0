"""Command line: python -m compare simulate | sweep | gsa | report ...

Exit codes: 0 ok, 1 the solve failed (simulate) or no run of a sweep succeeded,
2 bad input (the message names what is wrong; also a damaged store, a different
sweep in --out, or another sweep writing into it), 3 a file cannot be written
(disk full, read-only; the last complete file stays), 130 interrupted (Ctrl-C or
SIGTERM; a second one exits at once). docs/faults.md says what is guaranteed.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from concurrent.futures import BrokenExecutor
from pathlib import Path

import numpy as np

from firetruck_core.metrics import METRICS
from firetruck_core.parameters import ParameterSet, nominal, validate_value
from firetruck_core.road import (ISO8608_GD0, ROAD_LEAD, SAMPLE_SPACING as ROAD_SPACING, SineRoad,
                                 parse_road, write_profile_csv)

from . import (calibrate, designs, executors, gsa, gsa_report, interrupts, models, report,
               reproduce, ride, store, verify)
from .plan import (MODEL_CHOICES, STUDY_ACCURACY as SWEEP_ACCURACY, GlobalPlan, Plan,
                   model_names, parse_levels, with_study_accuracy)
from .provenance import versions
from .sensitivity import most_sensitive
from .sweep import default_hard_wall_s, run_sweep

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_STORE_WRITE, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class UsageError(Exception):
    """Bad input from the command line: reported in one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: one line, exit 2, no traceback
        raise UsageError(f"{self.prog}: {message}")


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


MAX_PARAMETER_FILE_BYTES = 1 << 20  # a parameter set is a few hundred bytes


def load_parameter_file(path: str) -> ParameterSet:
    """FILE.toml over nominal: a regular UTF-8 file (a byte-order mark is accepted) of at
    most MAX_PARAMETER_FILE_BYTES; UsageError naming the file otherwise."""
    try:
        text = store.decode_text(store.read_regular_file(path, MAX_PARAMETER_FILE_BYTES), path)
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


def add_parameter_options(p: argparse.ArgumentParser,
                          file_flags: tuple[str, ...] = ("--params", "--param-file")) -> None:
    """--set and the parameter-file option (sweep uses --params for names: --param-file only)."""
    p.add_argument("--set", dest="assignments", action="append", default=[],
                   metavar="NAME=VALUE", help="change one parameter (v in km/h); repeatable")
    p.add_argument(*file_flags, dest="params_file", metavar="FILE.toml", action=_Once,
                   help="parameter set file ([parameters] table; missing names stay nominal)")


class _Once(argparse.Action):
    """An option that may be given once: a second value (or its alias) is refused, not
    silently preferred (`--params a.toml --param-file b.toml`)."""

    def __call__(self, parser, namespace, values, option_string=None):
        if getattr(namespace, self.dest) is not None:
            raise UsageError(f"{option_string} {values}: a parameter file is already given "
                             f"({getattr(namespace, self.dest)}); give one")
        setattr(namespace, self.dest, values)


MAX_STEPS_LIMIT = 10**12  # the compiled solver counts steps in a 64-bit integer


def _step_budget(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not 1 <= n <= MAX_STEPS_LIMIT:
        raise argparse.ArgumentTypeError(f"{n} is out of range: need 1 <= N <= {MAX_STEPS_LIMIT:.0e}")
    return n


def add_model_options(p: argparse.ArgumentParser, method_flag: str = "--method") -> None:
    """The trucks' model and solver options (gsa names the solver's `--solver-method`: its
    `--method` is the design's)."""
    p.add_argument("--kinematics", choices=("small-angle", "exact"),
                   help="analytic: small-angle (default, the paper's) or exact; mbs: exact only")
    p.add_argument("--gravity", action="store_true", default=None,
                   help="gravity with static pre-load (off by default, as in the paper)")
    p.add_argument("--rear-road", choices=("as-written", "zero-before-delay"),
                   help="rear road input before the wheelbase delay (default as-written)")
    p.add_argument("--rms-t-start", type=float, metavar="SECONDS",
                   help="discard the first SECONDS from the RMS (default 0)")
    p.add_argument("--road", metavar="sine|iso8608:CLASS|csv:FILE",
                   help="the road: the spec's sine from A and lambda (default), a random ISO "
                        "8608 profile of class A-H, or a measured profile (columns "
                        "distance_m,elevation_m)")
    p.add_argument("--road-seed", type=int, metavar="N",
                   help="seed of the random road (default 0): the same seed, the same road")
    p.add_argument("--linear-core", type=float, metavar="DELTA",
                   help="analytic: linear core |x| < DELTA for exponents below 1 "
                        "(a stated regularisation; default 0 = off)")
    p.add_argument(method_flag, dest="solver_method",
                   help="solver method (analytic: a scipy method, default DOP853)")
    p.add_argument("--backend", help="analytic: numba (compiled DOP853, default) or scipy")
    p.add_argument("--accuracy", type=float, metavar="E",
                   help="relative RMS error a run aims at and checks (the analytic stiff path's "
                        "continuation, the MBS accuracy check); sweep, reproduce and gsa "
                        f"default to {SWEEP_ACCURACY:g}, simulate to each model's tight default")
    p.add_argument("--rtol", type=float, help="analytic: relative tolerance of the explicit integrator")
    p.add_argument("--atol", type=float, help="analytic: absolute tolerance of the explicit integrator")
    p.add_argument("--max-steps", type=_step_budget, help="per-run step budget; exceeded = failed")
    p.add_argument("--max-wall-s", type=float, help="per-run wall-clock budget in s; exceeded = failed")


def road_option(args):
    """--road / --road-seed as a RoadSpec (None: neither given, the model's default sine)."""
    if args.road is None and args.road_seed is None:
        return None
    try:
        return parse_road(args.road or "sine", 0 if args.road_seed is None else args.road_seed)
    except ValueError as exc:
        raise UsageError(f"--road: {exc}") from None


def model_options(args) -> dict:
    """The model/solver options of add_model_options (None = the model's default)."""
    return dict(gravity=args.gravity, rear_road=args.rear_road, rms_t_start=args.rms_t_start,
                road=road_option(args), accuracy=args.accuracy,
                linear_core=args.linear_core, method=args.solver_method, backend=args.backend,
                rtol=args.rtol, atol=args.atol, max_steps=args.max_steps,
                max_wall_s=args.max_wall_s)


def model_settings(model: str, args) -> object:
    try:
        return models.make_settings(model, args.kinematics, **model_options(args))
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def cmd_simulate(args) -> int:
    params = base_parameters(args.params_file, args.assignments)
    settings = model_settings(args.model, args)
    response = models.simulate(args.model, params, settings)
    if args.json:
        print(json.dumps({**response.summary(), "versions": versions(args.model)}))
    else:
        print(f"model {response.model} ({response.kinematics} kinematics), "
              f"parameter set {params.name}")
        if response.ok:
            print(f"RMS of body acceleration: {response.rms:.9g} m/s^2")
        else:
            print(f"FAILED: {response.reason}")
        s = response.stats
        print(f"solver {response.solver.get('method')}: {s.steps} steps, "
              f"{s.function_evaluations} function evaluations, {s.wall_s:.3f} s")
    return EXIT_OK if response.ok else EXIT_FAILED


def _names(text: str | None) -> tuple[str, ...] | None:
    """--params as given (the plan checks the names against the model's parameters)."""
    return None if text is None else tuple(n.strip() for n in text.split(",") if n.strip())


def study_base(args, specs: tuple):
    """The base point of a study: for the trucks the parameter set (nominal, FILE.toml,
    --set); for a user's model the --set changes to its nominal values (checked by it)."""
    if all(m in models.TRUCKS for m in specs):
        return base_parameters(args.params_file, args.assignments)
    if args.params_file:
        raise UsageError("--param-file is a truck parameter set; change a user model's "
                         "parameters with --set NAME=VALUE")
    changes = {}
    for text in args.assignments:
        name, value = split_assignment(text)
        if name in changes:
            raise UsageError(f"parameter {name!r} is set twice with --set")
        changes[name] = value.strip(" \t")
    return changes


def _specs(args) -> tuple:
    try:
        return model_names(args.model)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def study_options(args, specs: tuple) -> dict:
    return with_study_accuracy(specs, model_options(args))


def study_plan(args, make) -> Plan | GlobalPlan:
    """A study's plan from the command line: `make(**common)` builds it (an OAT or a global
    plan) from what every study takes; each model's Settings are built once, so that bad
    input of either kind is a UsageError before anything runs."""
    specs = _specs(args)
    base = study_base(args, specs)
    try:
        plan = make(models=specs, params=_names(args.params), base=base,
                    kinematics=args.kinematics, options=study_options(args, specs))
        plan.record()
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    return plan


def sweep_plan(args) -> Plan:
    return study_plan(args, lambda **common: Plan(levels=parse_levels(args.levels), **common))


def _directory(text: str, option: str) -> str:
    """A store directory argument: an empty one would silently mean the current directory."""
    if not text.strip():
        raise UsageError(f"{option} is empty: give a directory")
    return text


def cmd_sweep(args) -> int:
    make_executor = execution(args)
    plan = sweep_plan(args)
    code = run_study(plan, args, make_executor)
    if code == EXIT_OK and not args.quiet:
        print(oat_summary(args.out, args.output))
    return code


def oat_summary(directory: str, output: str) -> str:
    """The sweep's summary: the most sensitive parameter of each model by `output`."""
    rep = report.build(directory, output)
    tops = {m: most_sensitive(by_param) for m, by_param in rep["results"].items()}
    return (f"most sensitive by {output}: "
            + "; ".join(f"{m} {top} (set 4 membership "
                        f"{rep['results'][m][top]['membership'][3]:.3f})" if top
                        else f"{m} none" for m, top in tops.items())
            + f"; the report: {report_command(directory, output)}")


def report_command(directory: str, output: str) -> str:
    return (f"python -m compare report {shlex.quote(directory)}"
            + (f" --output {output}" if output != "rms" else ""))


def execution(args):
    """The executor factory of --jobs / --executor (checked before any plan is built)."""
    _directory(args.out, "--out")
    try:
        make_executor = executors.executor_factory(args.jobs, args.executor)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.hard_wall_s is not None and not (math.isfinite(args.hard_wall_s)
                                             and args.hard_wall_s > 0):
        raise UsageError(f"--hard-wall-s {args.hard_wall_s!r}: must be finite and > 0 seconds")
    if args.hard_wall_s is not None and args.executor is not None:
        raise UsageError("--hard-wall-s needs --jobs: Dask workers cannot be killed from the "
                         "sweep (--max-steps and --max-wall-s still stop a run)")
    return make_executor


def run_study(plan, args, make_executor) -> int:
    """Run a plan (OAT or global) into --out: resumable, interruptible, exit codes as above."""
    hard_wall_s = args.hard_wall_s or default_hard_wall_s(plan)
    try:  # before any run: an output the store will not hold
        store.output_column(args.output, plan.record(), args.out)
    except store.StoreError as exc:
        raise UsageError(f"--output: {exc}") from None
    # SIGTERM (a batch scheduler, `kill`) saves what finished, as Ctrl-C does; a second
    # signal exits at once (compare.interrupts).
    previous = interrupts.install()
    try:
        result = run_sweep(plan, args.out, make_executor=make_executor,
                           hard_wall_s=hard_wall_s, progress=not args.quiet, output=args.output)
    except store.StoreWriteError as exc:
        print(f"error: {exc}; the store keeps its last complete table, nothing after it "
              "is claimed; rerun the same command to resume", file=sys.stderr)
        return EXIT_STORE_WRITE
    except store.StoreError as exc:
        raise UsageError(str(exc)) from None
    except executors.ExecutorUnavailable as exc:
        raise UsageError(str(exc)) from None
    except KeyboardInterrupt:
        print(f"interrupted: finished runs are saved in {args.out}; "
              "rerun the same command to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenExecutor as exc:
        print(f"error: the worker pool broke ({exc}); finished runs are saved in "
              f"{args.out}; rerun the same command to resume", file=sys.stderr)
        return EXIT_FAILED
    finally:
        interrupts.restore(previous)
    if result.stale_lock:
        print(f"note: took over the lock of a sweep that ended without releasing it "
              f"({store.describe_holder(result.stale_lock)}; killed?)", file=sys.stderr)
    if result.lock_problem:
        print(f"warning: the store was not locked ({result.lock_problem}): a second sweep "
              "into it at the same time would not have been refused", file=sys.stderr)
    if result.rejected:
        print(f"warning: {len(result.rejected)} row(s) of the store were not trusted and were "
              f"rerun; first: {result.rejected[0]}", file=sys.stderr)
    n_ok = sum(r["status"] == "ok" for r in result.rows)
    if not args.quiet:
        print(f"{len(result.rows)} of {plan.n_runs()} runs in {args.out} "
              f"({result.new} new in {result.wall_s:.1f} s): {n_ok} ok, "
              f"{len(result.rows) - n_ok} failed")
    return EXIT_OK if n_ok else EXIT_FAILED


def global_plan(args) -> GlobalPlan:
    return study_plan(args, lambda **common: GlobalPlan(
        method=args.method, range_pct=designs.parse_range(args.range),
        bounds=designs.parse_bounds(args.bounds), trajectories=args.trajectories,
        n=args.samples, seed=args.seed, **common))


def run_count(plan: GlobalPlan) -> str:
    """What a global study costs, in runs, said before it starts."""
    d, design = len(plan.params), plan.design
    per_model = (f"r (D + 1) = {design.trajectories} x {d + 1}" if plan.method == "morris"
                 else f"N (2D + 2) = {design.n} x {2 * d + 2}")
    return (f"{plan.method} on {', '.join(plan.models)}: {per_model} = {design.size()} runs "
            f"per model, {plan.n_runs()} runs in all (those already in the store are not "
            "rerun)")


def cmd_gsa(args) -> int:
    make_executor = execution(args)
    plan = global_plan(args)
    if not args.quiet:
        print(run_count(plan), flush=True)
    code = run_study(plan, args, make_executor)
    if code == EXIT_OK and not args.quiet:
        print(global_summary(args.out, args.output))
    return code


def global_summary(directory: str, output: str) -> str:
    """The study's summary: each model's parameters by the main index of `output` (the three
    first; no OAT store beside: that is the report's)."""
    provenance = store.read_provenance(directory)
    method = provenance["design"]["method"]
    results = gsa.analyze(provenance, store.read_rows(directory, provenance),
                          store.table_of(provenance).column(output))
    index = gsa.MAIN_INDEX[method]
    ranked = {m: gsa.ranking(r["indices"], method) if r["indices"] else None
              for m, r in results.items()}
    return (f"most influential by {index} of {output}: "
            + "; ".join(f"{m} {', '.join(order[:3])}" if order else f"{m} no indices"
                        for m, order in ranked.items())
            + f"; indices, agreement and figures: {report_command(directory, output)}")


def add_output_option(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--output", default="rms", metavar="NAME",
                   help=f"the output {what}: {', '.join(METRICS)} (default rms, the spec's; "
                        "a model of yours has one, rms)")


def add_execution_options(p: argparse.ArgumentParser) -> None:
    """Where the runs go: --jobs here or --executor (Dask), the hard wall limit, --quiet."""
    where = p.add_mutually_exclusive_group()  # one way to run: --jobs here, or --executor
    where.add_argument("--jobs", type=int, default=1, metavar="N",
                       help="worker processes (default 1: serial, in this process)")
    where.add_argument("--executor", metavar="dask://HOST:PORT|dask-local[:N]",
                       help="run on an existing Dask scheduler, or on a Dask LocalCluster of "
                            "N worker processes started here (needs the dask extra)")
    p.add_argument("--hard-wall-s", type=float, metavar="SECONDS",
                   help="with --jobs >= 2: a run still going after SECONDS has its worker "
                        "killed and is recorded failed (default 2 x max-wall-s + 60)")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary")


def add_sweep_options(p: argparse.ArgumentParser, default_model: str,
                      user_models: bool = True) -> None:
    """What a sweep is: models, parameters, levels, execution, model and parameter options."""
    if user_models:
        p.add_argument("--model", default=default_model, metavar="analytic|mbs|both|MODULE:NAME",
                       help=f"the trucks, or a model of yours: NAME in the importable MODULE "
                            f"(default {default_model})")
    else:
        p.add_argument("--model", choices=tuple(MODEL_CHOICES), default=default_model,
                       help=f"analytic, mbs or both (default {default_model})")
    p.add_argument("--params", metavar="NAME,NAME...",
                   help="parameters to sweep, in this order (default all of the model's: the "
                        "trucks' 23 in Table 2 order)")
    p.add_argument("--levels", default="1:200:1", metavar="START:STOP:STEP",
                   help="levels in whole percent of the base value; STOP is always the last "
                        "level (1:10:4 is 1, 5, 9, 10) (default 1:200:1)")
    add_execution_options(p)
    add_model_options(p)
    add_parameter_options(p, ("--param-file",))


def cmd_reproduce(args) -> int:
    out = Path(_directory(args.out, "--out"))
    command = "python -m compare " + " ".join(shlex.quote(a) for a in args.argv)
    args.out = str(out / "study")
    code = run_study(sweep_plan(args), args, execution(args))
    if code != EXIT_OK:
        return code
    try:
        path = reproduce.write_reproduction(out, sweep_plan(args), args.calibration, command)
    except OSError as exc:
        print(f"error: cannot write the reproduction into {out}: {exc.strerror}", file=sys.stderr)
        return EXIT_STORE_WRITE
    if not args.quiet:
        print(f"reproduction written to {path}")
    return EXIT_OK


def cmd_ride(args) -> int:
    """The ride-comfort page: comfort against speed on ISO 8608 roads, the OAT ranking on a
    class-C road beside the sine road's (compare.ride)."""
    out = Path(_directory(args.out, "--out"))
    classes = args.classes.upper()
    if not classes or any(c not in ISO8608_GD0 for c in classes):
        raise UsageError(f"--classes {args.classes!r}: letters of the ISO 8608 classes A-H")
    speeds = _speeds(args.speeds)
    if args.seeds < 1:
        raise UsageError(f"--seeds {args.seeds}: need at least 1 random profile per class")
    try:
        oat_levels = parse_levels(args.oat_levels)
    except ValueError as exc:
        raise UsageError(f"--oat-levels: {exc}") from None
    command = "python -m compare " + " ".join(shlex.quote(a) for a in args.argv)
    path = ride.write_page(out, MODEL_CHOICES[args.model], classes, speeds, args.seeds,
                           None if args.oat_model == "none" else args.oat_model, oat_levels,
                           args.jobs, not args.quiet, command)
    if not args.quiet:
        print(f"ride-comfort page written to {path}")
    return EXIT_OK


def _speeds(text: str) -> tuple[int, ...]:
    """--speeds START:STOP:STEP in whole km/h, STOP included; each a valid v."""
    try:
        start, stop, step = (int(x) for x in text.split(":"))
        if step < 1 or stop < start:
            raise ValueError
    except ValueError:
        raise UsageError(f"--speeds {text!r}: expected START:STOP:STEP in whole km/h with "
                         "START <= STOP and STEP >= 1, e.g. 20:100:10") from None
    speeds = tuple(range(start, stop + 1, step))
    for v in speeds:
        try:
            validate_value("v", v)
        except ValueError as exc:
            raise UsageError(f"--speeds: {exc}") from None
    return speeds


def cmd_calibrate(args) -> int:
    try:
        points = calibrate.grid_points(
            calibrate.parse_floats(args.amplitudes, "A"),
            calibrate.parse_floats(args.wavelengths, "lambda"),
            calibrate.parse_floats(args.speeds, "v"),
            [_on_off(x) for x in args.gravity_variants.split(",")],
            [_rear_road(x) for x in args.rear_roads.split(",")])
        if args.pairs_every < 1 or args.max_steps < 1:
            raise ValueError("--pairs-every and --max-steps must be >= 1")
        for pt in points:  # validate every road before hours of work
            nominal().replace({"A": pt.A, "lambda": pt.lambda_, "v": pt.v})
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    try:
        calibrate.calibrate(Path(args.out), points, args.pairs_every, args.max_steps,
                            progress=not args.quiet)
    except KeyboardInterrupt:
        print(f"interrupted: finished points are kept in {args.out}/points; "
              "rerun the same command to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:
        print(f"error: cannot write into {args.out}: {exc.strerror}", file=sys.stderr)
        return EXIT_STORE_WRITE
    print((Path(args.out) / "calibration.md").read_text())
    return EXIT_OK


def _on_off(text: str) -> bool:
    if text.strip() not in ("off", "on"):
        raise ValueError(f"--gravity variants are 'off' and 'on', got {text!r}")
    return text.strip() == "on"


def _rear_road(text: str) -> str:
    if text.strip() not in ("as-written", "zero-before-delay"):
        raise ValueError(f"--rear-road variants are 'as-written' and 'zero-before-delay', "
                         f"got {text!r}")
    return text.strip()


def cmd_report(args) -> int:
    _directory(args.directory, "DIR")
    try:
        is_global = gsa_report.is_global(store.read_provenance(args.directory))
        if is_global:
            rep, text = gsa_report.write(args.directory, args.oat, args.output)
            as_json, files = gsa_report.to_json(rep), (gsa_report.FIGURE[rep["method"]],)
        else:
            if args.oat is not None:
                raise UsageError(f"--oat sets an OAT store beside a global one; "
                                 f"{args.directory} is an OAT store")
            rep, text = report.write(args.directory, args.output)
            as_json, files = report.to_json(rep), (report.RMS_PNG, report.SI_PNG)
    except store.StoreWriteError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_STORE_WRITE
    except store.StoreError as exc:
        raise UsageError(str(exc)) from None
    if not is_global and rep["in_progress"] is not None:
        print(f"note: a sweep is writing into {args.directory} now "
              f"({store.describe_holder(rep['in_progress'])}): the report is a snapshot of "
              f"{len(rep['rows'])} runs, {rep['missing']} still missing", file=sys.stderr)
    if args.json:
        print(json.dumps(as_json, allow_nan=False))
    else:
        print(text, end="")
        print(f"(written to {args.directory}: "
              f"{', '.join((report.REPORT_MD, report.REPORT_JSON, *files))})")
    return EXIT_OK


def cmd_verify(args) -> int:
    params = base_parameters(args.params_file, args.assignments)
    if params.A == 0:
        raise UsageError("verify needs a road (A > 0): with A = 0 there is nothing to compare")
    model = verify.MODELS[args.model]()
    start = time.perf_counter()
    rungs = verify.run_ladder(model, params)
    wall = time.perf_counter() - start
    if args.json:
        print(json.dumps(verify.to_json(model, params, rungs, wall), allow_nan=False))
    else:
        print(f"verification ladder: model {model.name} ({model.kinematics} kinematics), "
              f"parameter set {params.name}")
        for i, r in enumerate(rungs, 1):
            print(f"{i} {r.line()}")
        print(f"{sum(r.passed for r in rungs)} of {len(rungs)} rungs pass in {wall:.1f} s "
              f"(rungs 1-3 use shortened records, 4-5 the full {verify.T_STUDY:g} s)")
    return verify.exit_code(rungs)


def cmd_road(args) -> int:
    """Write the road as distance_m,elevation_m from s = -ROAD_LEAD to --length, 0.05 m apart."""
    if not (math.isfinite(args.length) and 0 < args.length <= 1e6):
        raise UsageError(f"--length {args.length!r}: must be in (0, 1e6] m")
    road = road_option(args) or parse_road("sine")
    profile = road.road(base_parameters(args.params_file, args.assignments))
    if not isinstance(profile, SineRoad) and profile.end < args.length:
        raise UsageError(f"--length {args.length:g} m: the profile ends at {profile.end:g} m")
    s = np.arange(-ROAD_LEAD, args.length + 1e-9, ROAD_SPACING)
    try:
        write_profile_csv(_directory(args.out, "--out"), s, profile.elevation(s))
    except OSError as exc:
        print(f"error: cannot write {args.out}: {exc.strerror}", file=sys.stderr)
        return EXIT_STORE_WRITE
    return EXIT_OK


def cmd_animate(args) -> int:
    from . import animation  # matplotlib and Pillow only when animating

    params = base_parameters(args.params_file, args.assignments)
    try:
        out = animation.animate(args.out, params, seconds=args.seconds, fps=args.fps,
                                exaggeration=args.exaggerate, kinematics=args.kinematics)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    except animation.RunFailed as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except OSError as exc:
        print(f"error: cannot write {args.out}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_STORE_WRITE
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB: {args.seconds:g} s at "
          f"{args.fps} frames/s, vertical motion x{args.exaggerate:g})")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m compare",
                     description="Fire-truck OAT sensitivity study: analytic ODE and Exudyn MBS")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("simulate", help="one simulation, prints its RMS")
    p.add_argument("--model", choices=models.MODELS, default="analytic")
    add_model_options(p)
    add_parameter_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("sweep", help="the OAT sweep into a resumable results store")
    add_sweep_options(p, default_model="analytic")
    add_output_option(p, "the summary analyses (the store records them all)")
    p.add_argument("--out", required=True, metavar="DIR", help="the results store directory")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("gsa", help="a global sensitivity study (Morris or Sobol') into a "
                                   "resumable results store")
    p.add_argument("--method", required=True, choices=tuple(designs.METHODS),
                   help="morris (elementary effects: r (D + 1) runs) or sobol (Saltelli: "
                        "N (2D + 2) runs)")
    p.add_argument("--model", default="analytic", metavar="analytic|mbs|both|MODULE:NAME",
                   help="the trucks, or a model of yours: NAME in the importable MODULE, with "
                        "`parameters` (name -> nominal value), called with a dict of values "
                        "and returning a float (default analytic)")
    p.add_argument("--params", metavar="NAME,NAME...",
                   help="parameters to vary (default all of the model's)")
    p.add_argument("--range", default="50:150", metavar="LOW:HIGH",
                   help="each parameter uniformly within LOW..HIGH percent of its base value "
                        "(default 50:150)")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=LOW:HIGH",
                   help="absolute bounds for one parameter (overrides --range); repeatable")
    p.add_argument("--samples", type=int, metavar="N",
                   help=f"Sobol': N, a power of 2 (default {GlobalPlan.DEFAULT_SAMPLES})")
    p.add_argument("--trajectories", type=int, metavar="R",
                   help=f"Morris: trajectories (default {GlobalPlan.DEFAULT_TRAJECTORIES})")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="seed of the sampling and of the bootstrap intervals (default 0)")
    add_execution_options(p)
    add_model_options(p, method_flag="--solver-method")
    add_parameter_options(p, ("--param-file",))
    add_output_option(p, "the summary analyses (the store records them all)")
    p.add_argument("--out", required=True, metavar="DIR", help="the results store directory")
    p.set_defaults(func=cmd_gsa)

    p = sub.add_parser("reproduce", help="the paper's study on both models, checked against "
                                         "its Table 2 and findings (DIR/reproduction.md)")
    add_sweep_options(p, default_model="both", user_models=False)
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output directory (the study's store goes to DIR/study)")
    p.add_argument("--calibration", metavar="CAL_DIR",
                   help="include the best points of a `calibrate` run from CAL_DIR")
    p.set_defaults(func=cmd_reproduce, output="rms")  # the paper's study is of the RMS

    p = sub.add_parser("ride", help="ride comfort on ISO 8608 roads against speed, and the OAT "
                                    "ranking on a class-C road (DIR/ride.md)")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--model", choices=tuple(MODEL_CHOICES), default="both",
                   help="the models of the comfort-against-speed study (default both)")
    p.add_argument("--classes", default=ride.CLASSES, metavar="LETTERS",
                   help=f"ISO 8608 road classes (default {ride.CLASSES})")
    p.add_argument("--speeds", default="20:100:10", metavar="START:STOP:STEP",
                   help="speeds in km/h (default 20:100:10)")
    p.add_argument("--seeds", type=int, default=ride.SEEDS, metavar="N",
                   help=f"random profiles per class, seeds 0..N-1 (default {ride.SEEDS})")
    p.add_argument("--oat-model", choices=("analytic", "mbs", "none"), default="analytic",
                   help="the model of the OAT ranking study (default analytic; none: leave "
                        "it out)")
    p.add_argument("--oat-levels", default="5:200:5", metavar="START:STOP:STEP",
                   help="levels of the OAT ranking study, percent of the base value "
                        "(default 5:200:5)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes of the OAT study")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_ride)

    p = sub.add_parser("calibrate", help="search the road (A, lambda, v) and model variants "
                                         "for the best match to the paper's Table 2")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--A", dest="amplitudes", default="0.02", metavar="A,A...",
                   help="road amplitudes in m (default 0.02)")
    p.add_argument("--lambda", dest="wavelengths", default="10,15,20,25,30,40",
                   metavar="L,L...", help="road wavelengths in m")
    p.add_argument("--v", dest="speeds", default="40,50,60", metavar="V,V...",
                   help="speeds in km/h")
    p.add_argument("--gravity", dest="gravity_variants", default="off", metavar="off,on",
                   help="gravity pre-load variants to try")
    p.add_argument("--rear-road", dest="rear_roads", default="as-written",
                   metavar="as-written,zero-before-delay", help="rear road variants to try")
    p.add_argument("--pairs-every", type=int, default=5, metavar="K",
                   help="sample the level pairs (i, i+1) every K levels (1 = full study)")
    p.add_argument("--max-steps", type=int, default=100_000,
                   help="per-run step budget (default 100000: crawling runs fail fast)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("road", help="write a road profile as CSV (distance_m,elevation_m)")
    p.add_argument("--road", metavar="sine|iso8608:CLASS|csv:FILE", default="sine",
                   help="the road (default the sine of the parameter set's A and lambda)")
    p.add_argument("--road-seed", type=int, metavar="N", help="seed of a random road (default 0)")
    p.add_argument("--length", type=float, required=True, metavar="METERS",
                   help="write the road up to this distance (from -20 m, behind the start)")
    p.add_argument("--out", required=True, metavar="FILE.csv")
    add_parameter_options(p)
    p.set_defaults(func=cmd_road)

    p = sub.add_parser("report", help="tables, agreement and figures of a results store")
    p.add_argument("directory", metavar="DIR")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_output_option(p, "analysed (one the store holds)")
    p.add_argument("--oat", metavar="OAT_DIR",
                   help="a global store only: set the OAT fuzzy ranking of this OAT store "
                        "beside the global one (default: DIR/oat if it is a store)")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("verify", help="the verification ladder on one model and point")
    p.add_argument("--model", choices=tuple(verify.MODELS), default="mbs",
                   help="the model under test (default mbs)")
    add_parameter_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_verify)

    p = sub.add_parser("animate", help="a GIF of the truck riding the road, the ODE and the "
                                       "MBS overlaid")
    p.add_argument("--out", required=True, metavar="FILE.gif")
    p.add_argument("--seconds", type=float, default=8.0,
                   help="simulated seconds shown, in real time (default 8)")
    p.add_argument("--fps", type=int, default=12, help="frames per second (default 12)")
    p.add_argument("--exaggerate", type=float, default=10.0, metavar="K",
                   help="vertical motion drawn K times its size (default 10; stated in the "
                        "title)")
    p.add_argument("--kinematics", choices=("small-angle", "exact"),
                   help="of the ODE (default small-angle, the paper's); the MBS is exact")
    add_parameter_options(p)
    p.set_defaults(func=cmd_animate)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        argv = sys.argv[1:] if argv is None else list(argv)
        args = build_parser().parse_args(argv)
        args.argv = argv  # for the "regenerate with" line of generated reports
        return args.func(args)
    except UsageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
