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
import sys
from pathlib import Path

import numpy as np

from firetruck_core.road import ROAD_LEAD, SAMPLE_SPACING as ROAD_SPACING, SineRoad, parse_road
from firetruck_core.road import write_profile_csv

from compare import api
from compare.cli import interrupts
from compare.cli import options as opt
from compare.cli.options import (EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK,
                                 EXIT_STORE_WRITE, UsageError, model_list, usage)
from compare.cli.study_commands import (base_of, cmd_gsa, cmd_reproduce, cmd_sweep,
                                         command_line, guarded)
from compare.cli.parser import build_parser as _build_parser
from compare.studies import calibrate, regenerate, ride


def cmd_simulate(args) -> int:
    specs = model_list(args.model)
    if len(specs) != 1 or not api.registered(specs):
        return simulate_models(args, specs)
    params = opt.base_parameters(args.params_file, args.assignments)
    options = opt.model_options(args)
    response = usage(api.simulate, args.model, params, kinematics=args.kinematics, **options)
    output, unit = _truck_output(args.model, args.output)
    if args.json:
        text = json.dumps({**response.summary(), "versions": api.versions(args.model),
                           **({"output": {"name": output, "unit": unit,
                                          "value": _value_of(response.summary(), output)}}
                              if args.output is not None else {})})
        print(text, flush=True)
        return EXIT_OK if response.ok else EXIT_FAILED
    print(f"model {response.model} ({response.kinematics} kinematics), "
          f"parameter set {params.name}")
    what = "RMS of body acceleration" if output == "rms" else output
    value = _value_of(response.summary(), output) if response.ok else None
    if response.uncertain:
        print(f"{what}: {value:.9g} {unit}, UNCERTAIN: the accuracy check did not reach the "
              f"accuracy asked for (error estimate {response.error_estimate:.3g})")
    elif response.ok:
        print(f"{what}: {value:.9g} {unit}")
    else:
        print(f"FAILED: {response.reason}")
    s = response.stats
    print(f"solver {response.solver.get('method')}: {s.steps} steps, "
          f"{s.function_evaluations} function evaluations, {s.wall_s:.3f} s")
    return EXIT_OK if response.ok else EXIT_FAILED


def _truck_output(model: str, output: str | None) -> tuple[str, str]:
    """The output `simulate` prints of a truck (default rms) and its unit; UsageError for
    one the truck does not declare."""
    outputs = api.outputs_of(model)
    output = output or next(iter(outputs))
    if output not in outputs:
        raise UsageError(f"--output {output}: not an output of {model}; choose from "
                         f"{', '.join(outputs)}")
    return output, outputs[output].replace("m/s²", "m/s^2")


def simulate_models(args, specs) -> int:
    """`simulate` of several models, or of a model of yours: one run each, side by side."""
    result = usage(api.run_models, specs, base_of(args, specs), kinematics=args.kinematics,
                   output=args.output, **opt.model_options(args))
    if args.json:
        print(json.dumps(result, allow_nan=False), flush=True)
    else:
        output, unit = result["output"], result["unit"]
        for m in result["models"]:
            run, d = result["runs"][m], result["rel_diff"][m]
            value = _value_of(run, output)
            print(f"{m}: " + (f"{output} {value:.9g}{' ' + unit if unit else ''}"
                              if run["status"] != "failed" else f"FAILED: {run['reason']}")
                  + ("" if m == result["models"][0] or d is None
                     else f" (relative difference from {result['models'][0]}: {d:.3g})"))
    return EXIT_OK if all(r["status"] != "failed" for r in result["runs"].values()) \
        else EXIT_FAILED


def _value_of(run: dict, output: str):
    """The value of `output` in one run's record (a truck's summary holds its metrics)."""
    if "outputs" in run:
        return run["outputs"].get(output)
    return run["rms"] if output == "rms" else (run.get("metrics") or {}).get(output)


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
    usage(api.executor_factory, args.jobs)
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
    code, path = guarded(lambda: ride.write_page(out, jobs=args.jobs, progress=not args.quiet,
                                                 command=command_line(args), study=study),
                         out, f"finished runs are kept in {out}; rerun the same command to "
                              "resume")
    if code != EXIT_OK:
        return code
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
        calibrate.prepare(out, points, args.pairs_every, args.max_steps)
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
    if args.against is not None:
        return report_against(args)
    try:
        if not (math.isfinite(args.dpi) and 10 <= args.dpi <= 1200):
            raise UsageError(f"--dpi {args.dpi:g}: need 10 to 1200")
        written = api.write_report(args.directory, args.output, args.oat, dpi=args.dpi)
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


def report_against(args) -> int:
    """`report DIR --against OTHER`: the models of OTHER against DIR's reference."""
    opt.directory(args.against, "--against")
    if args.oat is not None:
        raise UsageError("--oat and --against: give one")
    try:
        compared = api.compare_stores(args.directory, args.against, args.output)
    except (api.StoreError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    if args.json:
        print(json.dumps(compared["json"], allow_nan=False))
    else:
        print(compared["markdown"], end="")
    return EXIT_FAILED if compared["json"]["flagged"] else EXIT_OK


def cmd_verify(args) -> int:
    specs = model_list(args.model)
    trucks = all(isinstance(m, str) and m in api.LADDER_MODELS for m in specs)
    sample = dict(points=args.points, seed=args.seed, tol=opt.tolerances(args.tol),
                  atol=args.atol, fixed=opt.names(args.fix) if args.fix else (),
                  bounds=opt.percent_bounds(args.bounds), output=args.output)
    if trucks:
        for option in ("csv", "plots"):
            if getattr(args, option):
                raise UsageError(f"--{option}: the per-point evidence is for models of yours; "
                                 "the trucks' ladder runs at one point")
        params = opt.base_parameters(args.params_file, args.assignments)
        result = usage(api.ladder, args.model, params, reference=args.reference, **sample)
    else:
        if args.params_file:
            raise UsageError("--param-file is a truck parameter set; hold a parameter of a "
                             "model of yours with --set NAME=VALUE")
        result = usage(api.ladder, args.model, reference=args.reference,
                       held=opt.user_changes(args.assignments), **sample)
    written = _verify_files(args, result)
    if args.json:
        print(json.dumps(result.to_json(), allow_nan=False))
    else:
        _print_ladder(result)
        for path in written or ():
            print(f"wrote {path}")
    if written is None:
        return EXIT_STORE_WRITE
    return EXIT_OK if result.passed else EXIT_FAILED


def _verify_files(args, result) -> list:
    """verify --csv and --plots: the per-point table and the figures; a file that cannot be
    written is an error (exit 3) after the ladder's result is printed."""
    written = []
    try:
        if args.csv is not None:
            written.append(api.write_ladder_csv(result, opt.directory(args.csv, "--csv")))
        if args.plots is not None:
            written += api.write_ladder_plots(result, _output_directory(args.plots, "--plots"))
    except api.WriteError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return None
    return written


def _print_ladder(result) -> None:
    if result.params is not None:
        model = result.model
        print(f"verification ladder: model {model.name} ({model.kinematics} kinematics), "
              f"parameter set {result.params.name}")
    else:
        print(f"verification ladder: {', '.join(m.name for m in result.models)}"
              + (" (the first is the reference)" if len(result.models) > 1 else ""))
        tols = ", ".join(f"{k} {'default' if v is None else format(v, 'g')}"
                         for k, v in result.tolerances.items())
        print(f"tolerances: {tols}")
    for i, r in enumerate(result.rungs, 1):
        print(f"{i} {r.line()}")
    print(f"{sum(r.passed for r in result.rungs)} of {len(result.rungs)} rungs pass in "
          f"{result.wall_s:.1f} s"
          + (f" (rungs 1-3 and 6 use shortened records, 4-5 the full {api.T_STUDY:g} s)"
             if result.params is not None else ""))


def cmd_modes(args) -> int:
    params = opt.base_parameters(args.params_file, args.assignments)
    result = usage(api.modes, args.model, params, gravity=args.gravity)
    # both models: they must agree (firetruck_core.modes.agree), or the exit code says not
    c = result.get("comparison")
    code = EXIT_OK if c is None or c["agree"] else EXIT_FAILED
    if args.json:
        print(json.dumps({m: r for m, r in result.items() if m != "comparison"},
                         allow_nan=False))
    else:
        _print_modes(result)
    if code != EXIT_OK:
        print(f"error: the models disagree: smallest MAC {c['min_mac']:.3g}, largest "
              f"frequency difference {c['max_frequency_rel_diff']:.3g} (relative)",
              file=sys.stderr)
    return code


def _print_modes(result: dict) -> None:
    for m, r in result.items():
        if m == "comparison":
            continue
        print(f"{m}: linearised about the {r['linearisation']}")
        for f, z, name, shape in zip(r["frequencies_hz"], r["damping_ratios"], r["names"],
                                     r["shapes"]):
            damping = "overdamped" if z is None else f"zeta {z:.4g}"
            print(f"  {f:9.5f} Hz  {damping:<18} {name:<15} shape (x_m, phi, x_f, x_r) "
                  f"= ({', '.join(f'{x:+.3f}' for x in shape)})")
    if "comparison" in result:
        c = result["comparison"]
        damping = c["max_damping_ratio_abs_diff"]
        print(f"analytic against mbs, modes paired by shape: smallest MAC {c['min_mac']:.9f}, "
              f"largest frequency difference {c['max_frequency_rel_diff']:.2e} (relative), "
              "largest damping-ratio difference "
              + ("n/a" if damping is None else f"{damping:.2e}"))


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
                                exaggeration=args.exaggerate, kinematics=args.kinematics,
                                dpi=args.dpi, size=animation.parse_size(args.size))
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


def cmd_explore(args) -> int:
    from compare.studies import explore  # Panel and Bokeh only when exploring

    if not 0 < args.port < 65536:
        raise UsageError(f"--port {args.port}: a port is 1-65535")
    try:
        explore.serve(args.port, show=args.show)
    except RuntimeError as exc:  # Panel is not installed
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except OSError as exc:
        print(f"error: cannot serve on 127.0.0.1:{args.port}: {exc.strerror or exc}",
              file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def cmd_regenerate(args) -> int:
    """Rebuild the committed results (compare.studies.regenerate), check or list them."""
    try:
        chosen = regenerate.selected(args.only)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.list:
        for result in chosen:
            print(f"{result.name} ({result.path}):")
            print("".join(f"    {regenerate.command_line(c)}\n" for c in result.commands), end="")
        return EXIT_OK
    if not args.check:
        try:
            regenerate.regenerate(args.only)
        except RuntimeError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_FAILED
        return EXIT_OK
    problems = regenerate.check(args.only)
    print("".join(f"{p}\n" for p in problems), end="")
    print(f"regenerate --check: {len(chosen)} result(s), {len(problems)} problem(s)",
          file=sys.stderr if problems else sys.stdout)
    return EXIT_FAILED if problems else EXIT_OK


HANDLERS = {"simulate": cmd_simulate, "sweep": cmd_sweep, "gsa": cmd_gsa,
            "reproduce": cmd_reproduce, "ride": cmd_ride, "calibrate": cmd_calibrate,
            "road": cmd_road, "report": cmd_report, "verify": cmd_verify, "modes": cmd_modes,
            "animate": cmd_animate, "explore": cmd_explore, "regenerate": cmd_regenerate}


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
