"""The commands of `python -m compare`: each parses, makes one API or study call, prints,
and returns its exit code.

Exit codes: 0 ok, 1 the solve failed (simulate), a rung failed (verify) or no run of a
sweep succeeded, 2 bad input (the message names what is wrong; also a damaged store, a
different sweep in --out, or another sweep writing into it), 3 a file cannot be written
(disk full, read-only; the last complete file stays), 130 interrupted (Ctrl-C or SIGTERM;
a second one exits at once). docs/faults.md says what is guaranteed.
"""

from __future__ import annotations

import json
import math
import shlex
import sys
from concurrent.futures import BrokenExecutor
from pathlib import Path

import numpy as np

from firetruck_core.road import ROAD_LEAD, SAMPLE_SPACING as ROAD_SPACING, SineRoad, parse_road
from firetruck_core.road import write_profile_csv

from compare import api
from compare.cli import interrupts
from compare.cli import options as opt
from compare.cli.options import (EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK,
                                 EXIT_STORE_WRITE, UsageError)
from compare.cli.parser import build_parser as _build_parser
from compare.studies import calibrate, reproduce, ride


def _usage(call, *args, **kwargs):
    """`call(...)`, a ValueError or TypeError from it as a UsageError (exit 2, one line)."""
    try:
        return call(*args, **kwargs)
    except (ValueError, TypeError) as exc:
        raise UsageError(str(exc)) from None


def cmd_simulate(args) -> int:
    params = opt.base_parameters(args.params_file, args.assignments)
    options = opt.model_options(args)
    response = _usage(api.simulate, args.model, params, kinematics=args.kinematics, **options)
    if args.json:
        text = json.dumps({**response.summary(), "versions": api.versions(args.model)})
        print(text, flush=True)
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


def study_common(args) -> dict:
    """What every study of the command line takes: models, parameters, base, kinematics and
    the trucks' options (a user's model: --set changes over its own nominal values)."""
    specs = _usage(api.model_names, args.model)
    trucks = all(isinstance(m, str) and m in api.TRUCKS for m in specs)
    if trucks:
        base = opt.base_parameters(args.params_file, args.assignments)
    elif args.params_file:
        raise UsageError("--param-file is a truck parameter set; change a user model's "
                         "parameters with --set NAME=VALUE")
    else:
        base = opt.user_changes(args.assignments)
    return dict(models=specs, params=opt.names(args.params), base=base,
                kinematics=args.kinematics, options=opt.model_options(args),
                output=args.output)


def sweep_study(args) -> api.OAT:
    """The OAT study of `sweep` (and `reproduce`), validated (UsageError otherwise)."""
    study = api.OAT(levels=opt.levels(args.levels), **study_common(args))
    _usage(lambda: study.plan().record())
    return study


def global_study(args) -> api.Morris | api.Sobol:
    """The global study of `gsa`, validated (UsageError otherwise)."""
    common = study_common(args)
    if args.method == "morris" and args.samples is not None:
        raise UsageError("--samples is Sobol's N; Morris takes --trajectories")
    if args.method == "sobol" and args.trajectories is not None:
        raise UsageError("--trajectories is Morris'; Sobol' takes --samples")
    ranges = dict(range=_usage(api.parse_range, args.range),
                  bounds=_usage(api.parse_bounds, args.bounds), seed=args.seed)
    if args.method == "morris":
        size = api.DEFAULT_TRAJECTORIES if args.trajectories is None else args.trajectories
        study = _usage(api.Morris, trajectories=size, **ranges, **common)
    else:
        size = api.DEFAULT_SAMPLES if args.samples is None else args.samples
        study = _usage(api.Sobol, samples=size, **ranges, **common)
    _usage(lambda: study.plan().record())
    return study


def execution(args):
    """The executor factory of --jobs / --executor (checked before any plan is built)."""
    opt.directory(args.out, "--out")
    make_executor = _usage(api.executor_factory, args.jobs, args.executor)
    opt.hard_wall(args)
    return make_executor


def _run(study, args, make_executor):
    """Run a study into --out; (exit code, result or None)."""
    # SIGTERM (a batch scheduler, `kill`) saves what finished, as Ctrl-C does; a second
    # signal exits at once (compare.cli.interrupts).
    previous = interrupts.install()
    try:
        return EXIT_OK, study.run(args.out, make_executor=make_executor,
                                  hard_wall_s=args.hard_wall_s, progress=not args.quiet)
    except api.WriteError as exc:
        print(f"error: {exc}; the store keeps its last complete table, nothing after it "
              "is claimed; rerun the same command to resume", file=sys.stderr)
        return EXIT_STORE_WRITE, None
    except (api.StoreError, api.ExecutorUnavailable) as exc:
        raise UsageError(str(exc)) from None
    except KeyboardInterrupt:
        print(f"interrupted: finished runs are saved in {args.out}; "
              "rerun the same command to resume", file=sys.stderr)
        return EXIT_INTERRUPTED, None
    except BrokenExecutor as exc:
        print(f"error: the worker pool broke ({exc}); finished runs are saved in "
              f"{args.out}; rerun the same command to resume", file=sys.stderr)
        return EXIT_FAILED, None
    finally:
        interrupts.restore(previous)


def run_study(study, args, make_executor):
    """Run a study (OAT or global) into --out and say what happened: (exit code, result)."""
    code, result = _run(study, args, make_executor)
    if result is None:
        return code, None
    sweep = result.sweep
    if sweep.stale_lock:
        print(f"note: took over the lock of a sweep that ended without releasing it "
              f"({api.describe_holder(sweep.stale_lock)}; killed?)", file=sys.stderr)
    if sweep.lock_problem:
        print(f"warning: the store was not locked ({sweep.lock_problem}): a second sweep "
              "into it at the same time would not have been refused", file=sys.stderr)
    if sweep.rejected:
        print(f"warning: {len(sweep.rejected)} row(s) of the store were not trusted and were "
              f"rerun; first: {sweep.rejected[0]}", file=sys.stderr)
    n_ok = sum(r["status"] == "ok" for r in sweep.rows)
    if not args.quiet:
        print(f"{len(sweep.rows)} of {study.n_runs()} runs in {args.out} "
              f"({sweep.new} new in {sweep.wall_s:.1f} s): {n_ok} ok, "
              f"{len(sweep.rows) - n_ok} failed")
    return (EXIT_OK if n_ok else EXIT_FAILED), result


def _summarised(study, args, make_executor) -> int:
    code, result = run_study(study, args, make_executor)
    if code == EXIT_OK and not args.quiet:
        print(_usage(result.summary))
    return code


def cmd_sweep(args) -> int:
    make_executor = execution(args)
    return _summarised(sweep_study(args), args, make_executor)


def cmd_gsa(args) -> int:
    make_executor = execution(args)
    study = global_study(args)
    if not args.quiet:
        print(study.cost(), flush=True)
    return _summarised(study, args, make_executor)


def _command_line(args) -> str:
    return "python -m compare " + " ".join(shlex.quote(a) for a in args.argv)


def cmd_reproduce(args) -> int:
    out = Path(opt.directory(args.out, "--out"))
    make_executor = execution(args)
    study = sweep_study(args)
    args.out = str(out / reproduce.STUDY_DIR)
    code, _ = run_study(study, args, make_executor)
    if code != EXIT_OK:
        return code
    try:
        path = reproduce.write_reproduction(out, study.plan(), args.calibration,
                                            _command_line(args))
    except api.WriteError as exc:
        print(f"error: cannot write the reproduction into {out}: {exc}", file=sys.stderr)
        return EXIT_STORE_WRITE
    if not args.quiet:
        print(f"reproduction written to {path}")
    return EXIT_OK


def _output_directory(text: str, option: str = "--out") -> Path:
    """An output directory to create (or reuse): UsageError (exit 2) if it is empty, or if
    it or a directory above it is a file. What cannot be created or written is the study's
    WriteError (exit 3)."""
    path = Path(opt.directory(text, option))
    for p in (path, *path.parents):
        if p.is_dir():
            break
        if p.exists() or p.is_symlink():
            where = "" if p == path else f" ({p} is a file)"
            raise UsageError(f"{option} {text}: not a directory{where}")
    return path


def cmd_ride(args) -> int:
    """The ride-comfort page (compare.studies.ride): every option checked, and the run
    count said, before the first run; an interrupt keeps the finished runs in the stores."""
    out = _output_directory(args.out)
    classes = opt.road_classes(args.classes)
    speeds = opt.speeds(args.speeds)
    if speeds[-1] > ride.MAX_SPEED:
        raise UsageError(f"--speeds {args.speeds}: at most {ride.MAX_SPEED} km/h")
    if not 1 <= args.seeds <= ride.MAX_SEEDS:
        raise UsageError(f"--seeds {args.seeds}: need at least 1 and at most {ride.MAX_SEEDS} "
                         "random profiles per class")
    oat_levels = opt.levels(args.oat_levels, "--oat-levels")
    _usage(api.executor_factory, args.jobs)
    try:
        study = ride.Ride(api.MODEL_CHOICES[args.model], classes, speeds, args.seeds,
                          None if args.oat_model == "none" else args.oat_model, oat_levels)
    except ValueError as exc:
        raise UsageError(f"ride: {exc}") from None
    if not args.quiet:
        print(study.cost(), flush=True)
    try:  # before any run: the directories, and a store that holds another study
        study.prepare(out)
    except api.WriteError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_STORE_WRITE
    except api.StoreError as exc:
        raise UsageError(str(exc)) from None
    previous = interrupts.install()
    try:
        path = ride.write_page(out, jobs=args.jobs, progress=not args.quiet,
                               command=_command_line(args), study=study)
    except api.WriteError as exc:  # (a store's too: StoreWriteError)
        print(f"error: {exc}; finished runs are kept in {out}; rerun the same command to "
              "resume", file=sys.stderr)
        return EXIT_STORE_WRITE
    except (api.StoreError, api.ExecutorUnavailable) as exc:  # another study, locked
        raise UsageError(str(exc)) from None
    except KeyboardInterrupt:
        print(f"interrupted: finished runs are saved in {out}; rerun the same command to "
              "resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenExecutor as exc:
        print(f"error: the worker pool broke ({exc}); finished runs are saved in {out}; "
              "rerun the same command to resume", file=sys.stderr)
        return EXIT_FAILED
    finally:
        interrupts.restore(previous)
    if not args.quiet:
        print(f"ride-comfort page written to {path}")
    return EXIT_OK


def cmd_calibrate(args) -> int:
    out = _output_directory(args.out)
    try:
        points = calibrate.grid_points(
            calibrate.parse_floats(args.amplitudes, "A"),
            calibrate.parse_floats(args.wavelengths, "lambda"),
            calibrate.parse_floats(args.speeds, "v"),
            [opt.on_off(x) for x in args.gravity_variants.split(",")],
            [opt.rear_road(x) for x in args.rear_roads.split(",")])
        if args.pairs_every < 1 or args.max_steps < 1:
            raise ValueError("--pairs-every and --max-steps must be >= 1")
        for pt in points:  # validate every road before hours of work
            api.parameters({"A": pt.A, "lambda": pt.lambda_, "v": pt.v})
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    try:  # before any run: DIR/points, and a file there that is not a point
        calibrate.prepare(out, points, args.pairs_every)
    except api.WriteError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_STORE_WRITE
    except calibrate.DamagedPoint as exc:
        raise UsageError(str(exc)) from None
    previous = interrupts.install()
    try:
        calibrate.calibrate(out, points, args.pairs_every, args.max_steps,
                            progress=not args.quiet)
    except KeyboardInterrupt:
        print(f"interrupted: finished points are kept in {out / calibrate.POINTS}; "
              "rerun the same command to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except api.WriteError as exc:
        print(f"error: {exc}; finished points are kept in {out / calibrate.POINTS}; rerun "
              "the same command to resume", file=sys.stderr)
        return EXIT_STORE_WRITE
    except calibrate.DamagedPoint as exc:  # damaged since prepare: another process
        raise UsageError(str(exc)) from None
    finally:
        interrupts.restore(previous)
    print(calibrate.page(out))
    return EXIT_OK


def cmd_report(args) -> int:
    opt.directory(args.directory, "DIR")
    try:
        written = api.write_report(args.directory, args.output, args.oat)
    except api.WriteError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_STORE_WRITE
    except (api.StoreError, ValueError) as exc:
        raise UsageError(str(exc).replace("oat sets", "--oat sets")) from None
    rep = written["report"]
    if not written["global"] and rep["in_progress"] is not None:
        print(f"note: a sweep is writing into {args.directory} now "
              f"({api.describe_holder(rep['in_progress'])}): the report is a snapshot of "
              f"{len(rep['rows'])} runs, {rep['missing']} still missing", file=sys.stderr)
    if args.json:
        print(json.dumps(written["json"], allow_nan=False))
    else:
        print(written["markdown"], end="")
        print(f"(written to {args.directory}: {', '.join(written['files'])})")
    return EXIT_OK


def cmd_verify(args) -> int:
    params = opt.base_parameters(args.params_file, args.assignments)
    result = _usage(api.ladder, args.model, params)
    if args.json:
        print(json.dumps(result.to_json(), allow_nan=False))
    else:
        model = result.model
        print(f"verification ladder: model {model.name} ({model.kinematics} kinematics), "
              f"parameter set {params.name}")
        for i, r in enumerate(result.rungs, 1):
            print(f"{i} {r.line()}")
        print(f"{sum(r.passed for r in result.rungs)} of {len(result.rungs)} rungs pass in "
              f"{result.wall_s:.1f} s (rungs 1-3 use shortened records, 4-5 the full "
              f"{api.T_STUDY:g} s)")
    return EXIT_OK if result.passed else EXIT_FAILED


def cmd_road(args) -> int:
    """Write the road as distance_m,elevation_m from s = -ROAD_LEAD to --length, 0.05 m apart."""
    if not (math.isfinite(args.length) and 0 < args.length <= 1e6):
        raise UsageError(f"--length {args.length!r}: must be in (0, 1e6] m")
    opt.directory(args.out, "--out")
    road = opt.road_option(args) or parse_road("sine")
    profile = road.road(opt.base_parameters(args.params_file, args.assignments))
    if not isinstance(profile, SineRoad) and profile.end < args.length:
        raise UsageError(f"--length {args.length:g} m: the profile ends at {profile.end:g} m")
    s = np.arange(-ROAD_LEAD, args.length + 1e-9, ROAD_SPACING)
    try:
        write_profile_csv(args.out, s, profile.elevation(s))
    except api.WriteError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_STORE_WRITE
    return EXIT_OK


def cmd_animate(args) -> int:
    from compare.studies import animation  # matplotlib and Pillow only when animating

    opt.directory(args.out, "--out")
    params = opt.base_parameters(args.params_file, args.assignments)
    try:
        out = animation.animate(args.out, params, seconds=args.seconds, fps=args.fps,
                                exaggeration=args.exaggerate, kinematics=args.kinematics)
    except api.WriteError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_STORE_WRITE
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


HANDLERS = {"simulate": cmd_simulate, "sweep": cmd_sweep, "gsa": cmd_gsa,
            "reproduce": cmd_reproduce, "ride": cmd_ride, "calibrate": cmd_calibrate,
            "road": cmd_road, "report": cmd_report, "verify": cmd_verify,
            "animate": cmd_animate}


def build_parser():
    """The parser of `python -m compare`, each command bound to its handler."""
    return _build_parser(HANDLERS)


def main(argv: list[str] | None = None) -> int:
    """Run `python -m compare ARGV`; returns the exit code."""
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
