"""One calibration, in plain Python: bags -> measured runs -> the fit ->
plant.yaml, report.md and the plots in the output folder (what the
`calibrate` command runs; see as_mil.calibrate_cli for its options).

The folder keeps the replays (replays/, one file per run and parameter
point): the same command again, after an interruption or not, takes every
replay made from there, and the least-squares steps, which are deterministic,
retrace the same path to where it stopped.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from as_sim.params import PlantParams

from .errors import BagUnusable, CalibrationError, UsageError
from .fit import (
    FITTABLE,
    Fit,
    Parametrisation,
    Replayer,
    check_names,
    draw_spread,
    error_figures,
    make_pool,
)
from .measured import MeasuredRun, Units, read_run
from .replay import ArrivalSchedule, Schedule
from .report import PLANT_YAML, PLOTS, REPORT_MD, plot_segments, write_plant_yaml, write_report

REPLAYS = "replays"
POOR_FIT = 0.20  # a run whose calibrated current RMS error is above this fraction fits badly


@dataclass
class CalibrationSpec:
    """What to calibrate, from what, where.

    Args:
        bags: the bags to fit.
        out: the output folder (made if missing).
        mass: kg for every bag, or None for each bag's name.
        fit: the parameters to fit (default: FITTABLE less those given).
        known: plant parameters given (--plant-params, then --set).
        units: how to read the engine data.
        max_gap: the analysis' --max-gap, s (None: its default).
        workers: local worker processes; dask: a scheduler's address instead.
        progress: draw the progress bar.
        seed: the replays' micro-slip noise seed.
        validate: bags to predict with the calibrated plant, not fitted on.
        schedule: the MiL schedule of the replays.
        mapping: where bags that are not ours keep our topics and fields.
    """

    bags: Sequence[str]
    out: str
    mass: float | None = None
    fit: Sequence[str] = ()
    known: Mapping[str, Any] = field(default_factory=dict)
    units: Units = field(default_factory=Units)
    max_gap: float | None = None
    workers: int = 1
    dask: str | None = None
    progress: bool = False
    seed: int = 1
    validate: Sequence[str] = ()
    schedule: Schedule = field(default_factory=ArrivalSchedule)
    mapping: Any = None  # devkit_analysis.bagio.BagMapping: a bag that is not ours

    def start(self) -> PlantParams:
        """The plant to start from.

        Raises:
            UsageError: a parameter that does not exist or a value out of range.
        """
        from as_sim.errors import PlantParameterError
        if "m" in self.known:
            raise UsageError(f"m={self.known['m']}: the mass is each bag's (its name) or --mass, "
                             "not a plant parameter to give")
        try:
            return PlantParams().with_overrides(**dict(self.known))
        except PlantParameterError as error:
            raise UsageError(str(error)) from None

    def names(self) -> tuple[str, ...]:
        """The parameters to fit.

        Raises:
            UsageError: see check_names; a parameter both fitted and given.
        """
        if self.fit:
            names = check_names(self.fit)
            given = [n for n in names if n in self.known]
            if given:
                raise UsageError(f"--fit {given[0]}: it is also given (--set or "
                                 "--plant-params): fit it or give it, not both")
            return names
        return tuple(n for n in FITTABLE if n not in self.known)


@dataclass
class Outcome:
    """What a calibration did: the exit status and the lines said."""

    status: int
    result: Any = None
    runs: list[MeasuredRun] = field(default_factory=list)
    left_out: list[str] = field(default_factory=list)
    files: list[str] = field(default_factory=list)
    validation: list[dict] = field(default_factory=list)


def read_runs(paths: Sequence[str], start: PlantParams, spec: CalibrationSpec,
              what: str = "fit") -> tuple[list[MeasuredRun], list[str]]:
    """The usable runs of `paths` and a line for each bag or segment left out."""
    runs, left_out = [], []
    for path in paths:
        try:
            run = read_run(path, start, spec.mass, spec.units, spec.max_gap, spec.mapping)
        except BagUnusable as error:
            left_out.append(f"{error} (left out of the {what})")
            continue
        runs.append(run)
        left_out += [f"{line} (left out of the {what})" for line in run.left_out]
    return runs, left_out


@contextlib.contextmanager
def held(out: str):
    """`out` for this calibration alone (a second one into it would mix their files)."""
    fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise CalibrationError(f"--out {out}: another calibration is writing into it; "
                                   "wait for its end, or give another --out") from None
        yield
    finally:
        os.close(fd)


def calibrate(spec: CalibrationSpec, echo: Callable[[str], None] = print) -> Outcome:
    """Run the calibration of `spec`.

    Returns:
        The outcome; status 0 every bag and segment fitted and every run fits
        well, 1 something left out or a run that fits badly (said), 2
        nothing to fit.

    Raises:
        UsageError: a bad parameter, name or mass (exit status 2).
        CalibrationError: the Dask scheduler cannot be reached, a replay the
            model refused, the folder in use.
        OSError: the folder cannot be written.
    """
    start = spec.start()
    names = spec.names()
    Parametrisation(names, start)  # refuses a fitted parameter that starts at 0
    runs, left_out = read_runs(spec.bags, start, spec)
    for line in left_out:
        echo(f"calibrate: {line}")
    if not runs:
        echo("calibrate: no bag has a whole segment to fit: nothing calibrated")
        return Outcome(2, left_out=left_out)
    for run in runs:
        for note in run.notes:
            echo(f"calibrate: note: {note}")
    if os.path.exists(spec.out) and not os.path.isdir(spec.out):
        raise UsageError(f"--out {spec.out}: is a file; give a folder")
    os.makedirs(spec.out, exist_ok=True)
    with held(spec.out):
        return _calibrate(spec, start, names, runs, left_out, echo)


def _calibrate(spec: CalibrationSpec, start: PlantParams, names: tuple[str, ...],
               runs: list[MeasuredRun], left_out: list[str],
               echo: Callable[[str], None]) -> Outcome:
    from tqdm import tqdm
    cache = os.path.join(spec.out, REPLAYS)
    pool = make_pool(spec.workers, spec.dask)
    bar = tqdm(unit="replay", file=sys.stderr, disable=not spec.progress, ncols=100,
               desc="calibrate")
    try:
        echo(f"calibrate: fitting {', '.join(names)} to {len(runs)} bag"
             f"{'s' if len(runs) != 1 else ''} on {pool.describe()}")

        counts = {"ran": 0, "cached": 0}

        def progress(done: int, ran: int) -> None:
            counts["ran"] += ran
            counts["cached"] += done - ran
            bar.set_postfix_str(f"{counts['ran']} run, {counts['cached']} from {REPLAYS}/",
                                refresh=False)
            bar.update(done)

        def replayer(subset: Sequence[MeasuredRun], par: Parametrisation, seed: int) -> Replayer:
            return Replayer(subset, par, pool, cache, seed, spec.schedule, progress)
        fit = Fit(runs, names, start, replayer, spec.seed)
        result = fit.run()
        bar.close()
        where = pool.describe()
        plots, validation = [], []
        calibrated = Parametrisation(tuple(result.calibrated), start)
        x = calibrated.x_of(result.calibrated)
        before = Replayer(runs, Parametrisation((), start), pool, cache, spec.seed,
                          spec.schedule).models([x[:0]])[0]
        after = Replayer(runs, calibrated, pool, cache, spec.seed, spec.schedule).models([x])[0]
        for run, b, a in zip(runs, before, after, strict=True):
            plots += plot_segments(os.path.join(spec.out, PLOTS), run, b, a)
        if spec.validate:
            checks, lines = read_runs(spec.validate, start, spec, "prediction")
            left_out += lines
            for line in lines:
                echo(f"calibrate: {line}")
            if checks:
                b_models = Replayer(checks, Parametrisation((), start), pool, cache, spec.seed,
                                    spec.schedule).models([x[:0]])[0]
                a_models = Replayer(checks, calibrated, pool, cache, spec.seed,
                                    spec.schedule).models([x])[0]
                other_draw = Replayer(checks, calibrated, pool, cache, spec.seed + 1,
                                      spec.schedule).models([x])[0]
                for run, b, a, a2 in zip(checks, b_models, a_models, other_draw, strict=True):
                    eb, ea = error_figures(b, run), error_figures(a, run)
                    validation.append({
                        "bag": run.name, "mass_kg": f"{run.mass:g}",
                        "current RMS error, start": f"{100 * eb['current_rms_error']:.2f} %",
                        "current RMS error, calibrated": f"{100 * ea['current_rms_error']:.2f} %",
                        "floor (another micro-slip draw)":
                            f"{100 * draw_spread(a, a2, run):.2f} %",
                        "speed RMS error, start": f"{100 * eb['speed_rms_error']:.2f} %",
                        "speed RMS error, calibrated": f"{100 * ea['speed_rms_error']:.2f} %"})
                    plots += plot_segments(os.path.join(spec.out, PLOTS), run, b, a)
    finally:
        bar.close()
        pool.close()
    poor = [f"{name}: the calibrated model's current RMS error is "
            f"{100 * e['current_rms_error']:.0f} % of the measured RMS current: the model does "
            "not fit this bag (is its mass right? is it this vehicle?)"
            for name, e in result.fitted_errors.items() if e["current_rms_error"] > POOR_FIT]
    for line in poor:
        echo(f"calibrate: {line}")
    plant_yaml = os.path.join(spec.out, PLANT_YAML)
    report_md = os.path.join(spec.out, REPORT_MD)
    write_plant_yaml(plant_yaml, result, {k: getattr(start, k) for k in spec.known},
                     [r.path for r in runs])
    text = write_report(report_md, result, runs, left_out + poor, where, validation, plots)
    echo(text.split("## Parameters", 1)[1].split("## Left out", 1)[0].strip())
    echo(f"calibrate: wrote {plant_yaml}, {report_md} and {len(plots)} plots in "
         f"{os.path.join(spec.out, PLOTS)}")
    status = 1 if left_out or poor else 0
    return Outcome(status, result, runs, left_out, [plant_yaml, report_md, *plots], validation)
