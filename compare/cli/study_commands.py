"""The study commands of `python -m compare`: sweep, gsa and reproduce run a study into a
resumable store through the API and say what happened (exit codes: compare.cli.commands).
"""

from __future__ import annotations

import shlex
import sys
from concurrent.futures import BrokenExecutor
from pathlib import Path

from compare import api
from compare.cli import interrupts
from compare.cli import options as opt
from compare.cli import parsing
from compare.cli.options import (EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_STORE_WRITE,
                                 UsageError, model_list, usage)
from compare.studies import reproduce


def base_of(args, specs) -> object:
    """The base point of the command's models: the trucks' parameter set (nominal, FILE.toml,
    --set), or --set changes over a model of yours' nominal values."""
    if api.registered(specs):
        return opt.base_parameters(args.params_file, args.assignments)
    if args.params_file:
        raise UsageError("--param-file is a truck parameter set; change a user model's "
                         "parameters with --set NAME=VALUE")
    return opt.user_changes(args.assignments)


def study_common(args) -> dict:
    """What every study of the command line takes: models, parameters, base, kinematics and
    the trucks' options."""
    specs = model_list(args.model)
    return dict(models=specs, params=opt.names(args.params), base=base_of(args, specs),
                kinematics=args.kinematics, options=opt.model_options(args),
                output=args.output)


def sweep_study(args) -> api.OAT:
    """The OAT study of `sweep` (and `reproduce`), validated (UsageError otherwise)."""
    study = api.OAT(levels=opt.levels(args.levels), **study_common(args))
    usage(lambda: study.plan().record())
    return study


def global_study(args):
    """The global study of `gsa` (Morris, Sobol', FAST, Delta or PAWN), validated (UsageError
    otherwise)."""
    common = study_common(args)
    # --samples for Morris, --trajectories for the others: refused by the one check
    usage(api.check_size_arguments, args.method, args.trajectories, args.samples)
    ranges = dict(range=usage(parsing.parse_range, args.range),
                  bounds=usage(parsing.parse_bounds, args.bounds), seed=args.seed,
                  groups=opt.groups(args.groups))
    study_class = api.GLOBAL_STUDIES[args.method]
    if args.method == "morris":
        size = api.DEFAULT_TRAJECTORIES if args.trajectories is None else args.trajectories
        study = usage(study_class, trajectories=size, **ranges, **common)
    else:
        size = api.DEFAULT_SIZES[args.method] if args.samples is None else args.samples
        study = usage(study_class, samples=size, **ranges, **common)
    usage(lambda: study.plan().record())
    return study


def execution(args):
    """The executor factory of --jobs / --executor (checked before any plan is built)."""
    opt.directory(args.out, "--out")
    make_executor = usage(api.executor_factory, args.jobs, args.executor)
    opt.hard_wall(args)
    return make_executor


def guarded(call, out, kept: str):
    """`call()` with Ctrl-C and SIGTERM saving what finished (a second signal exits at once,
    compare.cli.interrupts), and its failures as exit codes: (exit code, its value or None).
    `kept`: what the message of a failed write says is kept."""
    previous = interrupts.install()
    try:
        return EXIT_OK, call()
    except api.WriteError as exc:  # (a store's too: StoreWriteError)
        print(f"error: {exc}; {kept}", file=sys.stderr)
        return EXIT_STORE_WRITE, None
    except (api.StoreError, api.ExecutorUnavailable) as exc:  # another study, locked
        raise UsageError(str(exc)) from None
    except api.ArgumentError as exc:  # found before the first run (a road too short)
        raise UsageError(opt.flag_message(exc)) from None
    except KeyboardInterrupt:
        print(f"interrupted: finished runs are saved in {out}; "
              "rerun the same command to resume", file=sys.stderr)
        return EXIT_INTERRUPTED, None
    except BrokenExecutor as exc:
        print(f"error: the worker pool broke ({exc}); finished runs are saved in "
              f"{out}; rerun the same command to resume", file=sys.stderr)
        return EXIT_FAILED, None
    finally:
        interrupts.restore(previous)


def _run(study, args, make_executor):
    """Run a study into --out; (exit code, result or None)."""
    return guarded(lambda: study.run(args.out, make_executor=make_executor,
                                     hard_wall_s=args.hard_wall_s, progress=not args.quiet),
                   args.out, "the store keeps its last complete table, nothing after it is "
                             "claimed; rerun the same command to resume")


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
    counts = sweep.counts
    if not args.quiet:
        print(f"{len(sweep.rows)} of {study.n_runs()} runs in {args.out} "
              f"({sweep.new} new in {sweep.wall_s:.1f} s): {counts['ok']} ok, "
              + (f"{counts['uncertain']} uncertain (accuracy check short of the accuracy "
                 "asked for), " if counts["uncertain"] else "")
              + f"{counts['failed']} failed")
    return (EXIT_OK if sweep.results else EXIT_FAILED), result


def _summarised(study, args, make_executor) -> int:
    code, result = run_study(study, args, make_executor)
    if code == EXIT_OK and not args.quiet:
        try:
            print(usage(result.summary))
        except KeyboardInterrupt:  # after the last save: every run is in the store
            print(f"interrupted after the sweep finished: all {len(result.sweep.rows)} runs "
                  f"are saved in {args.out}; the summary was not printed (python -m compare "
                  f"report {args.out})", file=sys.stderr)
            return EXIT_INTERRUPTED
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


def command_line(args) -> str:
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
                                            command_line(args))
    except api.WriteError as exc:
        print(f"error: cannot write the reproduction into {out}: {exc}", file=sys.stderr)
        return EXIT_STORE_WRITE
    if not args.quiet:
        print(f"reproduction written to {path}")
    return EXIT_OK
