"""The command line's parser: one function per command adds its options."""

from __future__ import annotations

from firetruck_core.constants import KINEMATICS, REAR_ROAD
from firetruck_core.metrics import METRICS

from compare import __version__, api
from compare.cli.options import Once, Parser, step_budget
from compare.studies import ride


def add_parameter_options(p, file_flags: tuple[str, ...] = ("--params", "--param-file")) -> None:
    """--set and the parameter-file option (sweep uses --params for names: --param-file only)."""
    p.add_argument("--set", dest="assignments", action="append", default=[],
                   metavar="NAME=VALUE", help="change one parameter (v in km/h); repeatable")
    p.add_argument(*file_flags, dest="params_file", metavar="FILE.toml", action=Once,
                   help="parameter set file ([parameters] table; missing names stay nominal)")


def add_road_options(p) -> None:
    """--road and --road-seed."""
    p.add_argument("--road", metavar="sine|iso8608:CLASS|csv:FILE",
                   help="the road: the spec's sine from A and lambda (default), a random ISO "
                        "8608 profile of class A-H, or a measured profile (columns "
                        "distance_m,elevation_m)")
    p.add_argument("--road-seed", type=int, metavar="N",
                   help="seed of the random road (default 0): the same seed, the same road")


def add_model_options(p, method_flag: str = "--method") -> None:
    """The trucks' model and solver options (gsa names the solver's `--solver-method`: its
    `--method` is the design's)."""
    p.add_argument("--kinematics", choices=KINEMATICS,
                   help="analytic: small-angle (default, the paper's) or exact; mbs: exact only")
    p.add_argument("--gravity", action="store_true", default=None,
                   help="gravity with static pre-load (off by default, as in the paper)")
    p.add_argument("--rear-road", choices=REAR_ROAD,
                   help="rear road input before the wheelbase delay (default as-written)")
    p.add_argument("--rms-t-start", type=float, metavar="SECONDS",
                   help="discard the first SECONDS from the RMS (default 0)")
    add_road_options(p)
    p.add_argument("--linear-core", type=float, metavar="DELTA",
                   help="analytic: linear core |x| < DELTA for exponents below 1 "
                        "(a stated regularisation; default 0 = off)")
    p.add_argument(method_flag, dest="solver_method",
                   help="solver method (analytic: a scipy method, default DOP853)")
    p.add_argument("--backend", help="analytic: numba (compiled DOP853, default) or scipy")
    p.add_argument("--accuracy", type=float, metavar="E",
                   help="relative RMS error a run aims at and checks (the analytic stiff path's "
                        "continuation, the MBS accuracy check); sweep, reproduce and gsa "
                        f"default to {api.STUDY_ACCURACY:g}, simulate to each model's tight "
                        "default")
    p.add_argument("--rtol", type=float, help="analytic: relative tolerance of the explicit integrator")
    p.add_argument("--atol", type=float, help="analytic: absolute tolerance of the explicit integrator")
    p.add_argument("--max-steps", type=step_budget, help="per-run step budget; exceeded = failed")
    p.add_argument("--max-wall-s", type=float, help="per-run wall-clock budget in s; exceeded = failed")


def add_output_option(p, what: str) -> None:
    """--output NAME."""
    p.add_argument("--output", default=None, metavar="NAME",
                   help=f"the output {what}: one the model declares (default its first; the "
                        f"trucks': {', '.join(METRICS)}, default rms, the spec's)")


JOBS_HELP = ("worker processes (default: the processors this process may use, "
             "os.sched_getaffinity, or this process alone for a study too small to pay for "
             "their start-up; 1: serial, in this process)")


def add_execution_options(p) -> None:
    """Where the runs go: --jobs here or --executor (Dask), the hard wall limit, --quiet."""
    where = p.add_mutually_exclusive_group()  # one way to run: --jobs here, or --executor
    where.add_argument("--jobs", type=int, metavar="N", help=JOBS_HELP)
    where.add_argument("--executor", metavar="dask://HOST:PORT|dask-local[:N]",
                       help="run on an existing Dask scheduler, or on a Dask LocalCluster of "
                            "N worker processes started here (needs the dask extra)")
    p.add_argument("--hard-wall-s", type=float, metavar="SECONDS",
                   help="with --jobs >= 2: a run still going after SECONDS has its worker "
                        "killed and is recorded failed (default 2 x max-wall-s + 60)")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary")


def add_sweep_options(p, default_model: str, user_models: bool = True) -> None:
    """What a sweep is: models, parameters, levels, execution, model and parameter options."""
    if user_models:
        p.add_argument("--model", default=default_model, metavar="analytic|mbs|both|MODULE:NAME",
                       help=f"the trucks, or a model of yours: NAME in the importable MODULE "
                            f"(default {default_model})")
    else:
        p.add_argument("--model", choices=tuple(api.MODEL_CHOICES), default=default_model,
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


def _simulate(sub) -> None:
    p = sub.add_parser("simulate", help="one simulation, prints its RMS")
    p.add_argument("--model", default="analytic", metavar="analytic|mbs|both|MODULE:NAME[,...]",
                   help="a truck (default analytic), or several models side by side (a "
                        "comma-separated list; the first is the reference)")
    add_model_options(p)
    add_parameter_options(p)
    add_output_option(p, "printed and compared between the models")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _sweep(sub) -> None:
    p = sub.add_parser("sweep", help="the OAT sweep into a resumable results store")
    add_sweep_options(p, default_model="analytic")
    add_output_option(p, "the summary analyses (the store records them all)")
    p.add_argument("--out", required=True, metavar="DIR", help="the results store directory")


def _gsa(sub) -> None:
    p = sub.add_parser("gsa", help="a global sensitivity study (Morris, Sobol', eFAST, delta "
                                   "or PAWN) into a resumable results store")
    p.add_argument("--method", required=True, choices=api.GSA_METHODS,
                   help="morris (elementary effects: r (D + 1) runs), sobol (Saltelli: "
                        "N (2D + 2) runs), fast (eFAST: N D runs), delta (moment-independent, "
                        "on a Latin hypercube: N runs) or pawn (CDF-based, on a Latin "
                        "hypercube: N runs)")
    p.add_argument("--model", default="analytic", metavar="analytic|mbs|both|MODULE:NAME",
                   help="the trucks, or a model of yours: NAME in the importable MODULE, with "
                        "`parameters` (name -> nominal value), called with a dict of values "
                        "and returning a float or a mapping of its declared outputs "
                        "(docs/models.md; default analytic)")
    p.add_argument("--params", metavar="NAME,NAME...",
                   help="parameters to vary (default all of the model's)")
    p.add_argument("--range", default="50:150", metavar="LOW:HIGH",
                   help="each parameter uniformly within LOW..HIGH percent of its base value "
                        "(default 50:150)")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=LOW:HIGH",
                   help="absolute bounds for one parameter (overrides --range); repeatable")
    p.add_argument("--groups", metavar="NAME=P,P;NAME=P|FILE.toml|truck",
                   help="Morris and Sobol': indices of groups of parameters that move "
                        "together (SALib's groups): NAME=PARAM,PARAM;..., a FILE.toml with a "
                        "[groups] table, or truck (the trucks' natural groups: suspensions, "
                        "tires, masses, geometry, exponents, road); a parameter in no group "
                        "is a group of its own")
    p.add_argument("--samples", type=int, metavar="N",
                   help="the method's N: Sobol' base samples, a power of 2 (default "
                        f"{api.DEFAULT_SIZES['sobol']}); eFAST points per parameter, > 64 "
                        f"(default {api.DEFAULT_SIZES['fast']}); delta and PAWN samples "
                        f"(default {api.DEFAULT_SIZES['delta']}). Raised on an existing "
                        "Sobol' store, the store grows, reusing its runs")
    p.add_argument("--trajectories", type=int, metavar="R",
                   help=f"Morris: trajectories (default {api.DEFAULT_TRAJECTORIES}); raised on "
                        "an existing store, the store grows, reusing its runs")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="seed of the sampling and of the bootstrap intervals (default 0)")
    add_execution_options(p)
    add_model_options(p, method_flag="--solver-method")
    add_parameter_options(p, ("--param-file",))
    add_output_option(p, "the summary analyses (the store records them all)")
    p.add_argument("--out", required=True, metavar="DIR", help="the results store directory")


def _reproduce(sub) -> None:
    p = sub.add_parser("reproduce", help="the paper's study on both models, checked against "
                                         "its Table 2 and findings (DIR/reproduction.md)")
    add_sweep_options(p, default_model="both", user_models=False)
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output directory (the study's store goes to DIR/study)")
    p.add_argument("--calibration", metavar="CAL_DIR",
                   help="include the best points of a `calibrate` run from CAL_DIR")
    p.set_defaults(output="rms")  # the paper's study is of the RMS


def _ride(sub) -> None:
    p = sub.add_parser("ride", help="ride comfort on ISO 8608 roads against speed, and the OAT "
                                    "ranking on a class-C road (DIR/ride.md)")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--model", choices=tuple(api.MODEL_CHOICES), default="both",
                   help="the models of the comfort-against-speed study (default both)")
    p.add_argument("--classes", default=ride.CLASSES, metavar="LETTERS",
                   help=f"ISO 8608 road classes (default {ride.CLASSES})")
    p.add_argument("--speeds", default="20:100:10", metavar="START:STOP:STEP",
                   help=f"speeds in whole km/h, at most {ride.MAX_SPEED} (default 20:100:10)")
    p.add_argument("--seeds", type=int, default=ride.SEEDS, metavar="N",
                   help=f"random profiles per class, seeds 0..N-1 (default {ride.SEEDS}, at "
                        f"most {ride.MAX_SEEDS})")
    p.add_argument("--oat-model", choices=("analytic", "mbs", "none"), default="analytic",
                   help="the model of the OAT ranking study (default analytic; none: leave "
                        "it out)")
    p.add_argument("--oat-levels", default="5:200:5", metavar="START:STOP:STEP",
                   help="levels of the OAT ranking study, percent of the base value "
                        "(default 5:200:5)")
    p.add_argument("--jobs", type=int, metavar="N", help=JOBS_HELP)
    p.add_argument("--quiet", action="store_true", help="no run count, no progress bars")


def _calibrate(sub) -> None:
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


def _road(sub) -> None:
    p = sub.add_parser("road", help="write a road profile as CSV (distance_m,elevation_m)")
    p.add_argument("--road", metavar="sine|iso8608:CLASS|csv:FILE", default="sine",
                   help="the road (default the sine of the parameter set's A and lambda)")
    p.add_argument("--road-seed", type=int, metavar="N", help="seed of a random road (default 0)")
    p.add_argument("--length", type=float, required=True, metavar="METERS",
                   help="write the road up to this distance (from -20 m, behind the start)")
    p.add_argument("--out", required=True, metavar="FILE.csv")
    add_parameter_options(p)


def _report(sub) -> None:
    p = sub.add_parser("report", help="tables, agreement and figures of a results store")
    p.add_argument("directory", metavar="DIR")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_output_option(p, "analysed (one the store holds)")
    p.add_argument("--oat", metavar="OAT_DIR",
                   help="a global store only: set the OAT fuzzy ranking of this OAT store "
                        "beside the global one (default: DIR/oat if it is a store)")
    p.add_argument("--dpi", type=float, default=150, metavar="N",
                   help="resolution of the figures written (default 150; 300 for print)")
    p.add_argument("--against", metavar="OTHER",
                   help="compare the models of the store OTHER with the first model of DIR "
                        "(two stores of the same plan); prints, writes nothing")


def _verify(sub) -> None:
    p = sub.add_parser("verify", help="the verification ladder on a model or a pair")
    p.add_argument("--model", default="mbs", metavar="analytic|mbs|both|MODULE:NAME[,...]",
                   help="a truck (its six rungs; default mbs), or models of yours, the first "
                        "the reference (agreement, series, self-convergence, determinism, "
                        "order, reference points)")
    p.add_argument("--reference", metavar="FILE.csv",
                   help="reference points: parameter columns, expected, tolerance (absolute); "
                        "for a truck, a rung beside its six")
    p.add_argument("--points", type=int, default=None, metavar="N",
                   help="models of yours: agreement at the nominal point and N sampled points "
                        "(default 8)")
    p.add_argument("--seed", type=int, default=None,
                   help="models of yours: seed of the sampled points (default 0)")
    p.add_argument("--tol", action="append", default=[], metavar="RUNG=VALUE",
                   help="a rung's tolerance: agreement (relative, default 1e-4), series (of "
                        "the peak, 1e-3), self-convergence (default the run's error "
                        "estimate), order (|observed - formal|, 0.5), gci (default the "
                        "model's accuracy, else the agreement's), reference (absolute, for "
                        "rows without their own); repeatable")
    p.add_argument("--atol", type=float, default=None, metavar="X",
                   help="agreement where the reference's output is tiny: absolute tolerance "
                        "(default the agreement tolerance x the output's scale)")
    p.add_argument("--fix", metavar="NAME[,NAME]",
                   help="models of yours: parameters held at nominal in the sample")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=LO:HI",
                   help="models of yours: a parameter's sampled range in percent of nominal "
                        "(default 50:150); repeatable")
    p.add_argument("--output", default=None, metavar="NAME",
                   help="the output to verify (one the models declare; default their first)")
    p.add_argument("--csv", metavar="FILE.csv",
                   help="models of yours: write the per-point table (each point, each "
                        "model's output, the difference and its threshold)")
    p.add_argument("--plots", metavar="DIR",
                   help="models of yours: write the worst point's series and the per-point "
                        "differences against their thresholds (PNG)")
    add_parameter_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _modes(sub) -> None:
    p = sub.add_parser("modes", help="natural frequencies, damping ratios and mode shapes of "
                                     "the models, linearised at rest")
    p.add_argument("--model", choices=tuple(api.MODEL_CHOICES), default="both",
                   help="analytic, mbs or both (default both: compared mode by mode)")
    p.add_argument("--gravity", action="store_true",
                   help="linearise about the static equilibrium under gravity (any "
                        "exponents); without it, about zero deflection, which needs the "
                        "linear limit (spring exponents s_fs, s_rs, s_ft, s_rt = 1)")
    add_parameter_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _animate(sub) -> None:
    p = sub.add_parser("animate", help="a GIF of the truck riding the road, the ODE and the "
                                       "MBS overlaid")
    p.add_argument("--out", required=True, metavar="FILE.gif")
    p.add_argument("--seconds", type=float, default=8.0,
                   help="simulated seconds shown, in real time (default 8)")
    p.add_argument("--fps", type=int, default=12, help="frames per second (default 12)")
    p.add_argument("--exaggerate", type=float, default=10.0, metavar="K",
                   help="vertical motion drawn K times its size (default 10; stated in the "
                        "title)")
    p.add_argument("--kinematics", choices=KINEMATICS,
                   help="of the ODE (default small-angle, the paper's); the MBS is exact")
    p.add_argument("--dpi", type=float, default=80,
                   help="dots per inch of the frames (default 80; 40-300)")
    p.add_argument("--size", default="6.4x4", metavar="WxH",
                   help="frame size in inches (default 6.4x4; 12.8x7.2 at --dpi 150 fills "
                        "a 1920x1080 projector)")
    add_parameter_options(p)


def _explore(sub) -> None:
    p = sub.add_parser("explore", help="a local page with sliders for the parameters, the road "
                                       "and the speed: both models' response, their "
                                       "difference and agreement (needs Panel: the extra "
                                       "`explore`)")
    p.add_argument("--port", type=int, default=5006, help="port on 127.0.0.1 (default 5006)")
    p.add_argument("--show", action="store_true", help="open the page in a browser")


def _regenerate(sub) -> None:
    p = sub.add_parser("regenerate", help="rebuild every result committed under docs/ by the "
                                          "commands that made them, or check them")
    p.add_argument("--only", metavar="NAME", help="one result (see --list)")
    p.add_argument("--check", action="store_true",
                   help="run no model: is every committed report what its store gives today, "
                        "and does no committed provenance name a dirty revision? (exit 1 if not)")
    p.add_argument("--list", action="store_true", help="print the results and their commands")


COMMANDS = {"simulate": _simulate, "sweep": _sweep, "gsa": _gsa, "reproduce": _reproduce,
            "ride": _ride, "calibrate": _calibrate, "road": _road, "report": _report,
            "verify": _verify, "modes": _modes, "animate": _animate, "explore": _explore,
            "regenerate": _regenerate}


def build_parser(handlers: dict) -> Parser:
    """The parser of `python -m compare`; `handlers[command]` becomes each command's `func`."""
    parser = Parser(prog="python -m compare",
                    description="Fire-truck OAT sensitivity study: analytic ODE and Exudyn MBS")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name, add in COMMANDS.items():
        add(sub)
        sub.choices[name].set_defaults(func=handlers[name])
    return parser
