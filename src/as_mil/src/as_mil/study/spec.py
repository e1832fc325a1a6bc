"""What a tuning study is: the scenario, the filter, the masses and seeds, the
parameter sets to try (a grid, or the optimiser's search space), where its runs
go; what identifies one run (:class:`Task`, its :data:`Key`); and the
objectives a run is judged by beside the unfiltered run of its mass and seed
(:func:`figures_of`: the effort, the transfer time, the turn's success, the
targets missed)."""
from __future__ import annotations

import argparse
import difflib
import itertools
import math
import os
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from as_sim.errors import AsSimError

from ..case import CASE_FILTERS, TARGETS, Case, target_failures, target_measures
from ..errors import StudyError
from ..filters import filter_values

FILTERS = ("paper", "feedback")
# Where --optimize searches each tunable parameter: (low, high, log scale).
# Inside the parameter's own range (path_filter.parameters.BY_NAME) and
# around the filter's settings, which are its first trial.
SEARCH: dict[str, dict[str, tuple[float, float, bool]]] = {
    "paper": {"w_max": (0.5, 200.0, True), "T_phi": (0.005, 1.0, True),
              "T_w": (0.005, 1.0, True), "trail_c": (0.0, 0.1, False)},
    "feedback": {"w_max": (0.3, 5.0, True), "trail_c": (0.01, 0.1, False),
                 "torque_share": (0.2, 1.0, False), "lead_angle": (0.1, 1.2, False),
                 "flip_curvature": (0.0, 0.2, False), "T_yaw": (0.0, 2.0, False)},
}
# The turn on the spot's success: the constraints of --optimize.
TURN_TARGETS = ("turn_yaw_fraction", "turn_centre_travel_m")
MAX_RUNS = 100_000         # runs of one study (each a task held in memory): split a larger one


def tunable(filter: str) -> list[str]:
    """The Path Filter parameters a study of `filter` may vary: the Real
    parameters its estimator uses (not the scenario's phi_hat_init).

    Raises:
        StudyError: an unknown filter.
    """
    from path_filter.parameters import FEEDBACK_ONLY, PAPER_ONLY, PARAMETERS
    if filter not in FILTERS:
        raise StudyError(f"unknown filter {filter!r}: a study tunes one of {', '.join(FILTERS)}")
    unused = FEEDBACK_ONLY if filter == "paper" else PAPER_ONLY
    return [p.name for p in PARAMETERS
            if p.kind is float and p.name != "phi_hat_init" and p.name not in unused]


def numbers(text: str, what: str, kind: Callable[[str], Any] = float) -> list[Any]:
    """A comma-separated list of numbers, none twice.

    Args:
        text: the list.
        what: the option, for the messages.
        kind: float, int, or an argparse type of node_kit.argtypes (whose words
            the messages then are).

    Raises:
        StudyError: an empty list or item, a non-number, a value listed twice (naming `what`).
    """
    items = [item.strip() for item in text.split(",")]
    if not text.strip():
        raise StudyError(f"{what}: the list is empty; give values separated by commas")
    values: list[Any] = []
    for item in items:
        if not item:
            raise StudyError(f"{what}: {text!r} has an empty item; give values separated by "
                             "commas")
        try:
            value = kind(item)
        except argparse.ArgumentTypeError as error:
            raise StudyError(f"{what}: {error}") from None
        except ValueError:
            noun = "an integer" if kind is int else "a number"
            raise StudyError(f"{what}: {item!r} is not {noun}") from None
        if value in values:
            raise StudyError(f"{what}: {item} is listed twice")
        values.append(value)
    return values


def grid_values(filter: str, items: Iterable[str]) -> dict[str, list[float]]:
    """The `--grid NAME=V1,V2,...` items of a study of `filter`, checked.

    Raises:
        StudyError: not NAME=VALUES, a name given twice, an unknown parameter
            (with the close names) or one the filter does not use, a bad list,
            a value outside the parameter's range.
    """
    from path_filter.parameters import BY_NAME, STUDY_TUNING
    names = tunable(filter)
    grid: dict[str, list[float]] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise StudyError(f"--grid {item!r}: expected NAME=V1,V2,...")
        if name in grid:
            raise StudyError(f"--grid {name}: given twice; list all its values in one --grid")
        if name not in names:
            if name in BY_NAME:
                why = ("is not tuned by a study (the scenario sets it)" if name == "phi_hat_init"
                       else "is the filter's choice (--filter)" if name == "estimator"
                       else f"is not used by the {filter} filter")
                raise StudyError(f"--grid {name}: {name} {why}; the {filter} filter's tuning: "
                                 f"{', '.join(STUDY_TUNING[filter])}")
            close = difflib.get_close_matches(name, names, n=3, cutoff=0.6)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise StudyError(f"--grid {name}: unknown Path Filter parameter {name!r}{hint} (the "
                             f"{filter} filter's tuning: {', '.join(STUDY_TUNING[filter])})")
        values = numbers(text, f"--grid {name}")
        spec = BY_NAME[name]
        for value in values:
            if not spec.accepts(value):
                raise StudyError(f"--grid {name}: {value:g} is invalid: {spec.allowed()}")
        grid[name] = values
    return grid


def check_dask_address(address: str) -> str:
    """A Dask scheduler's address, PROTOCOL://HOST:PORT.

    Raises:
        StudyError: anything else.
    """
    if not re.fullmatch(r"(tcp|tls|ws|wss)://[^\s/:]+(:\d{1,5})", address):
        raise StudyError(f"--dask {address!r}: expected a scheduler address "
                         "tcp://HOST:PORT (as `dask scheduler` prints it)")
    return address


@dataclass(frozen=True)
class StudySpec:
    """What a study runs, and where.

    Args:
        out: the folder of study.csv and the rest (made if missing).
        scenario: the command profile (S_FIELD, ...).
        masses: kg.
        seeds: the micro-slip noise's seeds.
        filter: "paper" or "feedback".
        grid: parameter name -> values; the parameter sets are the product
            (empty and no optimize: the filter's own settings alone).
        optimize: trials of the optimiser (0: the grid alone); parameters
            of `grid` are held to its values there, the others searched
            within SEARCH.
        workers: local worker processes (without `dask`).
        dask: a Dask scheduler's address, tcp://HOST:PORT, to run on instead.
        progress: draw the progress bar on stderr.
        plant: plant parameters other than the mass, by name (a calibrated
            vehicle's plant.yaml); every run of the study is on that plant.
    """

    out: str
    scenario: str = "S_FIELD"
    masses: tuple[float, ...] = (150.0, 200.0, 250.0)
    seeds: tuple[int, ...] = (1, 2, 3)
    filter: str = "feedback"
    grid: Mapping[str, Sequence[float]] = field(default_factory=dict)
    optimize: int = 0
    workers: int = field(default_factory=lambda: os.cpu_count() or 1)
    dask: str | None = None
    progress: bool = False
    plant: Mapping[str, Any] = field(default_factory=dict)

    @property
    def params(self) -> list[str]:
        """The parameter columns: the filter's study tuning, then other grid names."""
        from path_filter.parameters import STUDY_TUNING
        tuning = list(STUDY_TUNING[self.filter])
        return tuning + [name for name in self.grid if name not in tuning]

    @property
    def varied(self) -> list[str]:
        """The parameters whose values differ between the sets: a grid's with
        more than one value, and what --optimize searches."""
        names = [n for n, vs in self.grid.items() if len(vs) > 1]
        if self.optimize:
            names += [n for n in SEARCH[self.filter] if n not in self.grid]
        return names

    def points(self) -> list[dict[str, float]]:
        """The grid's parameter sets, in full (the parameter columns' values in force).

        Raises:
            StudyError: a set the filter's rules refuse (|x_c| > trail_c, ...).
        """
        names = list(self.grid)
        return [self.values(dict(zip(names, combo, strict=True)))
                for combo in itertools.product(*(self.grid[n] for n in names))]

    def values(self, overrides: Mapping[str, float]) -> dict[str, float]:
        """The parameter columns' values in force with `overrides` on the filter's settings.

        Raises:
            StudyError: a set the filter's rules refuse.
        """
        try:
            full = filter_values(CASE_FILTERS[self.filter], overrides)
        except AsSimError as error:
            shown = ", ".join(f"{k}={v:g}" for k, v in overrides.items())
            raise StudyError(f"the parameter set {shown}: {error}") from None
        return {name: float(full[name]) for name in self.params}

    def check(self) -> None:
        """Refuse what the study cannot run, before it starts.

        Raises:
            StudyError: naming the setting.
        """
        from as_core.profiles import SCENARIOS
        if self.scenario not in SCENARIOS:
            raise StudyError(f"unknown scenario {self.scenario!r}; use one of "
                             f"{', '.join(SCENARIOS)}")
        tunable(self.filter)
        grid_values(self.filter, [f"{k}={','.join(repr(v) for v in vs)}"
                                  for k, vs in self.grid.items()])
        if not self.masses or not self.seeds:
            raise StudyError("a study needs at least one mass and one seed")
        if not (isinstance(self.optimize, int) and self.optimize >= 0):
            raise StudyError(f"--optimize {self.optimize!r}: it must be a number of trials >= 1")
        if not (isinstance(self.workers, int) and self.workers >= 1):
            raise StudyError(f"--workers {self.workers!r}: it must be a whole number >= 1")
        if self.dask is not None:
            check_dask_address(self.dask)
        if "m" in self.plant:
            raise StudyError("--plant-params: m is the study's --mass, not a plant parameter "
                             "to give")
        try:
            from as_sim.params import PlantParams
            PlantParams().with_overrides(**dict(self.plant))
        except AsSimError as error:
            raise StudyError(f"--plant-params: {error}") from None
        per_set = len(self.masses) * len(self.seeds)
        sets = self.optimize or math.prod(len(vs) for vs in self.grid.values())
        if per_set * (sets + 1) > MAX_RUNS:
            raise StudyError(f"{'--optimize' if self.optimize else '--grid'}: {sets} parameter "
                             f"sets x {len(self.masses)} masses x {len(self.seeds)} seeds are "
                             f"{per_set * sets} runs; at most {MAX_RUNS} in one study: "
                             "split it (several --out, or fewer values)")
        if self.optimize:
            fixed = {n for n, vs in self.grid.items() if len(vs) == 1}
            if not set(SEARCH[self.filter]) - fixed:
                raise StudyError("--optimize: --grid fixes every parameter the optimiser "
                                 f"searches ({', '.join(SEARCH[self.filter])}): nothing is left")
        self.points()

# ------------------------------------------------------------------ one run

Key = tuple[str, str, float, int, tuple[tuple[str, float], ...]]


def key_of(scenario: str, filter: str, mass: float, seed: int,
           params: Mapping[str, float]) -> Key:
    """What identifies a run in study.csv (the parameters in force, not how they were asked)."""
    return (scenario, filter, float(mass), int(seed),
            tuple(sorted((k, float(v)) for k, v in params.items())))


@dataclass
class Task:
    """A run to make: its case and its key."""

    case: Case
    key: Key
    point: Key | None = None  # the parameter set it belongs to (None: unfiltered)


def task(spec: StudySpec, filter: str, mass: float, seed: int,
         params: Mapping[str, float]) -> Task:
    """The Task of one run of `spec`."""
    key = key_of(spec.scenario, filter, mass, seed, params)
    return Task(Case(spec.scenario, mass, seed, filter, dict(params), dict(spec.plant)), key,
                point_key(params) if filter != "off" else None)


def point_key(params: Mapping[str, float]) -> Key:
    """What identifies a parameter set (its runs' keys without scenario, mass and seed)."""
    return ("", "", 0.0, 0, tuple(sorted((k, float(v)) for k, v in params.items())))


# ------------------------------------------------------------------ the objectives

def figures_of(measures: Mapping[str, Any], unfiltered: Mapping[str, Any]) -> dict[str, Any]:
    """A run's figures beside the unfiltered run: target_measures, the effort and the
    turn's success, the targets it misses."""
    figs = target_measures(measures, unfiltered)
    failed = target_failures(figs)
    turn = [figs[k] for k in TURN_TARGETS]
    return {**figs, "effort": figs["worst_peak_ratio"],
            "transfer_time_s": measures["transfer_time_s"],
            "turn_ok": None if None in turn else not _margins(figs),
            "misses": len(failed), "failed_targets": "; ".join(failed)}


def _margins(figs: Mapping[str, Any]) -> list[str]:
    """The turn targets `figs` miss (empty: the turn succeeded)."""
    return [k for k in TURN_TARGETS if figs.get(k) is not None and violation(k, figs[k]) > 0]


def violation(key: str, value: float) -> float:
    """How far `value` is beyond the bound of TARGETS[key] (<= 0: kept)."""
    op, bound, _ = TARGETS[key]
    return value - bound if op == "<=" else bound - value
