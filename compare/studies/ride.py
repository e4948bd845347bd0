"""Ride comfort on ISO 8608 roads: the page DIR/ride.md with its tables and figures.

    python -m compare ride --out DIR [--model both|analytic|mbs] [--classes ABCDE]
                           [--speeds 20:100:10] [--seeds 3] [--oat-levels 5:200:5]
                           [--oat-model analytic] [--jobs N] [--quiet]

Two studies, both through the public API (`compare.OAT`), each run into resumable stores
(so both take --jobs, resume after an interrupt and lock their stores):

- comfort against speed: the truck at nominal parameters on random roads of each class
  (`--seeds` profiles per class, the same seeds on every class and model), the ISO 2631-1
  Wk-weighted RMS of x_m'' against speed, with the standard's comfort bands, per model,
  and the MBS's relative difference from the analytic model. One OAT store per model,
  class and seed, DIR/comfort/MODEL-CLASS-seedS, sweeps the one parameter v over the
  speeds, each model at its own default accuracy (as `compare.simulate` runs it). Its
  levels are in percent of a base v of 1 km/h, so that a level's value (level / 100 x
  1 km/h) is the speed exactly (of the nominal 50 km/h, 2 x the speed in percent, the
  product is not exact for every whole speed: 7 km/h would be 7.000000000000001);
- the OAT ranking on a class-C road beside the sine road's: the same one-at-a-time plan
  (`--oat-levels`, percent of the base value; A and lambda, parameters of the sine only,
  left out on both so the two rankings cover the same parameters) on both roads, ranked
  by the fuzzy memberships (compare.analysis.sensitivity.ranking), with Spearman's and Kendall's
  rank correlation. Its stores are DIR/oat-sine and DIR/oat-iso8608-C.

`Ride(...)` holds both studies, validated when made (a bad option is a ValueError before
any run); `cost()` says what they cost, `prepare(DIR)` creates the stores' directories and
refuses one that holds another study, before any run; `write_page` runs them.
"""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from firetruck_core import OutputGrid
from firetruck_core.response import WITH_RESULT
from firetruck_core.files import make_dir, save_figure, write_text
from firetruck_core.metrics import METRICS, comfort as bands_of
from firetruck_core.road import ISO8608_GD0, RoadSpec

from compare.analysis import gsa
from compare.analysis import sensitivity
from compare.analysis.designs import MAX_LEVEL_PCT
from compare.engine import models as engine_models
from compare.engine.trucks import SINE_ROAD_PARAMS
from firetruck_core.parameters import NAMES
from compare.engine.provenance import git_revision, versions
from compare.reports.figures import DPI  # the project's figure rules: 150 dpi
from compare.studies import ride_page
from compare.studies.ride_page import (COMFORT_DIR, DATA, OAT_CLASS, PAGE, RANKING_FIGURE,
                                       RMS_T_START, SPEED_FIGURE)

CLASSES = "ABCDE"
SPEEDS = tuple(range(20, 101, 10))  # km/h
SEEDS = 3
MAX_SEEDS = 100  # 100 profiles per class and speed: beyond any use, and bounded
# The comfort stores' levels are percent of a base v of 1 km/h: 100 x the speed.
SPEED_BASE = 1.0  # km/h
MAX_SPEED = MAX_LEVEL_PCT // 100  # km/h (1000): the largest level an OAT plan takes
OAT_LEVELS = tuple(range(5, 201, 5))
OAT_OUTPUTS = ("rms", "rms_wk")  # the spec's output and the comfort metric
GRID = OutputGrid()  # the spec's 50 s at 0.01 s


def _n(count: int, word: str) -> str:
    """'1 class', '2 classes', '3 seeds'."""
    if count == 1:
        return f"{count} {word}"
    return f"{count} {word}{'es' if word.endswith('s') else 's'}"


def speed_levels(speeds) -> tuple[int, ...]:
    """The comfort store's levels of `speeds` (whole km/h): 100 x each speed, in percent of
    SPEED_BASE, so that each level's value is the speed exactly. An OAT needs two levels:
    a single speed gets a second one 0.01 km/h above it, run but not shown."""
    levels = [100 * int(v) for v in speeds]
    if len(levels) == 1:
        levels.append(levels[0] + 1)
    return tuple(levels)


def check_speeds(speeds) -> tuple[int, ...]:
    """`speeds` as increasing whole km/h in 1..MAX_SPEED, or ValueError naming what is wrong."""
    speeds = tuple(speeds)
    if not speeds or any(isinstance(v, bool) or not isinstance(v, (int, np.integer))
                         for v in speeds):
        raise ValueError(f"speeds {speeds!r}: give one or more whole km/h")
    if list(speeds) != sorted(set(speeds)) or speeds[0] < 1 or speeds[-1] > MAX_SPEED:
        raise ValueError(f"speeds {', '.join(map(str, speeds))}: need increasing whole km/h "
                         f"from 1 to {MAX_SPEED}")
    return tuple(int(v) for v in speeds)


def comfort_study(model: str, road_class: str, seed: int, speeds, base=None):
    """The OAT study of one comfort store: the nominal truck (with `base`'s changes) on the
    class's profile of `seed`, v swept over `speeds`, at the model's default accuracy."""
    from compare.api import OAT

    options = {"road": RoadSpec("iso8608", road_class=road_class, seed=seed),
               "rms_t_start": RMS_T_START, "grid": GRID,
               # as compare.simulate runs it, not at the study accuracy an OAT defaults to
               "accuracy": engine_models.make_settings(model).accuracy}
    return OAT(models=model, params=("v",), levels=speed_levels(speeds),
               base={**(base or {}), "v": SPEED_BASE}, options=options)


def comfort_store(out, model: str, road_class: str, seed: int) -> Path:
    return Path(out) / COMFORT_DIR / f"{model}-{road_class}-seed{seed}"


def ranking_studies(model: str, levels) -> dict:
    """The OAT studies of the ranking section, by road label: the sine road's and the
    class-C road's (seed 0), on every parameter but the sine's A and lambda."""
    from compare.api import OAT

    params = tuple(p for p in NAMES if p not in SINE_ROAD_PARAMS)
    roads = {"sine": None, f"iso8608-{OAT_CLASS}": RoadSpec("iso8608", road_class=OAT_CLASS)}
    return {label: OAT(models=model, params=params, levels=tuple(levels),
                       options={} if road is None else {"road": road})
            for label, road in roads.items()}


@dataclass
class Ride:
    """Both studies of the page, validated when made: a bad option is a ValueError (naming
    it) before anything runs. `oat_model=None` leaves the ranking study out."""

    models: tuple = ("analytic", "mbs")
    classes: str = CLASSES
    speeds: tuple = SPEEDS
    seeds: int = SEEDS
    oat_model: str | None = "analytic"
    oat_levels: tuple = OAT_LEVELS
    base: dict | None = None

    def __post_init__(self):
        self.models = tuple(self.models)
        if not self.models or any(m not in engine_models.MODELS for m in self.models) \
                or len(set(self.models)) < len(self.models):
            raise ValueError(f"models {self.models!r}: one or more of "
                             f"{', '.join(engine_models.MODELS)}, each once")
        if not self.classes or any(c not in ISO8608_GD0 for c in self.classes) \
                or len(set(self.classes)) < len(self.classes):
            raise ValueError(f"classes {self.classes!r}: letters of the ISO 8608 classes A-H, "
                             "each once")
        if isinstance(self.seeds, bool) or not isinstance(self.seeds, (int, np.integer)) \
                or not 1 <= self.seeds <= MAX_SEEDS:
            raise ValueError(f"seeds {self.seeds!r}: need at least 1 and at most {MAX_SEEDS} "
                             "random profiles per class")
        self.speeds = check_speeds(self.speeds)
        if self.oat_model not in (None, *engine_models.MODELS):
            raise ValueError(f"oat_model {self.oat_model!r}: one of "
                             f"{', '.join(engine_models.MODELS)}, or None")
        self.comfort = {(m, c, s): comfort_study(m, c, s, self.speeds, self.base)
                        for c in self.classes for s in range(self.seeds) for m in self.models}
        self.ranking = ({} if self.oat_model is None
                        else ranking_studies(self.oat_model, self.oat_levels))
        for study in (*self.comfort.values(), *self.ranking.values()):
            study.plan()  # a value out of range fails here, before any run

    def n_runs(self) -> int:
        return sum(s.n_runs() for s in (*self.comfort.values(), *self.ranking.values()))

    def cost(self) -> str:
        """What the studies cost in runs, in one line (said before they start)."""
        per_store = len(speed_levels(self.speeds))
        speeds = _n(len(self.speeds), "speed") + (
            " + 1 level 0.01 km/h above it (an OAT store needs two)"
            if per_store > len(self.speeds) else "")
        comfort = sum(s.n_runs() for s in self.comfort.values())
        line = (f"comfort: {_n(len(self.models), 'model')} x {_n(len(self.classes), 'class')} "
                f"x {_n(self.seeds, 'seed')} x {speeds} = {comfort}")
        if self.ranking:
            one = next(iter(self.ranking.values())).plan()
            oat = sum(s.n_runs() for s in self.ranking.values())
            line += (f", OAT: {one.models[0]} x {_n(len(one.params), 'parameter')} x "
                     f"{_n(len(one.levels), 'level')} x {len(self.ranking)} roads = {oat}")
        else:
            line += ", OAT: none"
        return (f"ride: {self.n_runs()} runs ({line}); those already in the stores are not "
                "rerun")

    def stores(self, out) -> dict:
        """Every study's store directory in `out` -> the study."""
        out = Path(out)
        stores = {comfort_store(out, *key): study for key, study in self.comfort.items()}
        stores.update({out / f"oat-{label}": study for label, study in self.ranking.items()})
        return stores

    def prepare(self, out) -> Path:
        """Before any run: create `out` and every store's directory (WriteError if one cannot
        be), and refuse a store that holds another study (StoreError naming it)."""
        from compare import store

        out = make_dir(out)
        for directory, study in self.stores(out).items():
            if (directory / store.PROVENANCE).is_file():
                diff = store.difference(store.read_provenance(directory),
                                        study.plan().record())
                if diff:
                    what = ("a comfort study of other speeds or settings (a level is a "
                            "speed in 0.01 km/h)" if directory.parent.name == COMFORT_DIR
                            else "another OAT study")
                    raise store.StoreError(f"{directory} holds {what}: {diff}; use another "
                                           "--out, or the options it was made with")
            make_dir(directory)
        return out

    def comfort_runs(self, out, jobs: int = 1, progress: bool = False) -> list[dict]:
        """Run (or resume) the comfort stores; one record per (model, class, seed, speed),
        from the stores' rows: the metrics of the run, or its failure."""
        by_key = {}
        for (m, c, s), study in self.comfort.items():
            directory = comfort_store(out, m, c, s)
            result = study.run(directory, jobs=jobs, progress=progress and _missing(directory))
            for row in result.report["rows"]:  # the store's rows, read back
                v, rest = divmod(row["level_pct"], 100)
                if rest == 0 and v in self.speeds:  # not the level a single speed adds
                    by_key[(m, c, s, v)] = row
        records = []
        for c in self.classes:
            for s in range(self.seeds):
                for v in self.speeds:
                    for m in self.models:
                        row = by_key[(m, c, s, v)]
                        ok = row["status"] in WITH_RESULT  # uncertain: with its estimate
                        records.append({"model": m, "class": c, "seed": s, "v": v,
                                        "status": row["status"],
                                        "message": None if row["status"] == "ok"
                                        else row["reason"],
                                        # (a store of format 3 has no travel, tire_load)
                                        **({k: row[k] for k in METRICS if k in row}
                                           if ok else {})})
        return records

    def oat_rankings(self, out, jobs: int = 1, progress: bool = False) -> dict | None:
        """Run (or resume) the ranking study; per output (the spec's rms and rms_wk) the
        fuzzy ranking on each road and the rank correlations between them."""
        from compare.api import StudyResult

        if not self.ranking:
            return None
        stores = {}
        for label, study in self.ranking.items():
            stores[label] = Path(out) / f"oat-{label}"
            study.run(stores[label], jobs=jobs, progress=progress and _missing(stores[label]))
        plan = next(iter(self.ranking.values())).plan()
        model = plan.models[0]
        by_output = {}
        for output in OAT_OUTPUTS:
            results = {}
            for label, directory in stores.items():
                by_param = StudyResult(directory, output=output).report["results"][model]
                results[label] = {
                    "ranking": sensitivity.ranking(by_param),
                    "results": {p: {"si_worst": r["si_worst"], "membership": r["membership"],
                                    "failed": r["failed"]} for p, r in by_param.items()}}
            sine, rough = (results[k]["ranking"] for k in self.ranking)
            by_output[output] = {"roads": results,
                                 "correlation": gsa.rank_correlation(sine, rough)}
        return {"model": model, "levels": [min(plan.levels), max(plan.levels)],
                "params": list(plan.params), "roads": list(self.ranking),
                "outputs": by_output}


def _missing(directory: Path) -> bool:
    """Whether the store at `directory` lacks runs (a progress bar of no runs is noise)."""
    from compare.api import StudyResult
    from compare.store import PROVENANCE, StoreError

    if not (directory / PROVENANCE).is_file():
        return True
    try:
        return StudyResult(directory).report["missing"] > 0
    except StoreError:  # damaged: the run says so
        return True


def comfort_runs(models, classes=CLASSES, speeds=SPEEDS, seeds=SEEDS, base=None, out=None,
                 jobs: int = 1, progress: bool = False) -> list[dict]:
    """One record per (model, class, seed, speed): the metrics of the run, or its failure;
    `base`: changes to the nominal parameters (a dict), the speed set per run. The runs go
    to the comfort stores in `out` (resumed from them), or to a temporary directory."""
    study = Ride(tuple(models), classes, tuple(speeds), seeds, oat_model=None, base=base)
    if out is not None:
        return study.comfort_runs(study.prepare(out), jobs, progress)
    with tempfile.TemporaryDirectory(prefix="firetruck-ride-") as tmp:
        return study.comfort_runs(study.prepare(tmp), jobs, progress)


def comfort_table(records: list[dict], models) -> dict:
    """Per model, class and speed: the mean, min and max of rms_wk over the seeds (None
    where a run failed) and the bands of the mean; per class and speed the largest
    relative difference of the later models' rms_wk from the first's over the seeds."""
    table = {}
    for m in models:
        for c in sorted({r["class"] for r in records}):
            for v in sorted({r["v"] for r in records}):
                runs = [r for r in records if (r["model"], r["class"], r["v"]) == (m, c, v)]
                values = [r["rms_wk"] for r in runs if r["status"] in WITH_RESULT]
                whole = len(values) == len(runs)
                table.setdefault(m, {}).setdefault(c, {})[v] = {
                    "mean": float(np.mean(values)) if whole else None,
                    "min": min(values) if whole else None,
                    "max": max(values) if whole else None,
                    "failed": len(runs) - len(values)}
    differences = {}
    if len(models) > 1:
        first = models[0]
        by_key = {(r["model"], r["class"], r["seed"], r["v"]): r for r in records}
        for (m, c, s, v), r in by_key.items():
            if m == first:
                continue
            ref = by_key[(first, c, s, v)]
            if r["status"] not in WITH_RESULT or ref["status"] not in WITH_RESULT:
                continue
            d = abs(r["rms_wk"] - ref["rms_wk"]) / ref["rms_wk"]
            key = f"{c}:{v}"
            differences[key] = max(differences.get(key, 0.0), d)
    return {"rms_wk": table, "max_rel_diff": differences}


def write_page(out, models=("analytic", "mbs"), classes=CLASSES, speeds=SPEEDS, seeds=SEEDS,
               oat_model: str | None = "analytic", oat_levels=OAT_LEVELS, jobs: int = 1,
               progress: bool = False, command: str = "python -m compare ride",
               study: Ride | None = None) -> Path:
    """Run both studies (each resumes from its stores) and write DIR/ride.md, its data and
    figures; `oat_model=None` leaves the ranking section out. `study`: the studies, made
    (and their cost said) beforehand; the other options are then its own."""
    study = study or Ride(tuple(models), classes, tuple(speeds), seeds, oat_model,
                          tuple(oat_levels))
    out = study.prepare(out)
    models = list(study.models)
    runs = study.comfort_runs(out, jobs, progress)
    comfort = comfort_table(runs, models)
    bands = {m: {c: {v: _bands(x["mean"]) for v, x in by_v.items()}
                 for c, by_v in by_class.items()} for m, by_class in comfort["rms_wk"].items()}
    oat = study.oat_rankings(out, jobs, progress)
    # through JSON once: the page is drawn from exactly what ride.json holds (speeds as keys
    # become strings there), so re-drawing it from the file gives the same page
    data = json.loads(json.dumps({
        "command": command, "models": models, "classes": list(study.classes),
        "speeds": list(study.speeds), "seeds": study.seeds, "rms_t_start": RMS_T_START,
        "runs": runs, "comfort": comfort, "bands": bands, "oat": oat,
        "versions": versions(models), "git_revision": git_revision()}))
    write_text(out / DATA, json.dumps(data, indent=1, allow_nan=False) + "\n")
    save_figure(ride_page.speed_figure(data), out / SPEED_FIGURE, dpi=DPI)
    if oat is not None:
        save_figure(ride_page.ranking_figure(data["oat"]), out / RANKING_FIGURE, dpi=DPI)
    write_text(out / PAGE, ride_page.markdown(data))
    return out / PAGE


def _bands(rms_wk: float | None) -> list[str]:
    return [] if rms_wk is None else bands_of(rms_wk)
