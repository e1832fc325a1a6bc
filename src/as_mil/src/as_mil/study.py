"""The tuning study of the Path Filter (issue 10), in plain Python: MiL cases
(as_mil.case) over a grid of parameter sets or an optimiser's trials, on
local processes or a Dask cluster, into one table.

A study is a scenario, a filter, masses and seeds, and the parameter sets
to try: the product of ``grid`` (name -> values), or ``optimize`` trials of
optuna (two objectives, both minimised over the masses and seeds: the
*effort*, the worst peak-current ratio over the command's segments against
the unfiltered run, and the *transfer time*, the worst sum of the segments'
times to reach their command; the turn on the spot's success, yaw >= 95 %
and centre travel <= 0.15 m, as constraints). Each parameter set runs at
every mass and seed; the unfiltered runs of each mass and seed run first,
since every ratio is against them.

Into ``out``: ``study.csv``, one row per run (the parameters in force, mass,
seed, the target figures, every measure of as_mil.case.measures flat, and
the measures as JSON, from which the summaries are made), appended one whole
line per finished run, so that an interrupted or killed study keeps what it
finished and the same call resumes it (the runs already there are not run
again); ``pareto.png`` (effort against transfer time, one point per
parameter set, the paper's w_max trade-off of §3.1); ``best.yaml``, the
chosen set as rosparam YAML for path_filter_node; ``targets.md``, issue
10's target table for no filter, the filter's own settings and the chosen
set, the worst over the seeds per mass.

The best set: the fewest targets missed (as_mil.case.TARGETS and the
casters flipping alike, judged over every mass and seed), then the shortest
transfer time, then the lowest effort.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import contextlib
import csv
import difflib
import io
import itertools
import json
import math
import os
import re
import sys
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from as_sim.errors import AsSimError

from .case import (
    CASE_FILTERS,
    TARGETS,
    Case,
    markdown_table,
    run_case,
    target_failures,
    target_measures,
    worst_of,
)
from .errors import StudyError
from .mil import filter_values, written_atomically

STUDY_CSV, PARETO_PNG, BEST_YAML, TARGETS_MD = "study.csv", "pareto.png", "best.yaml", "targets.md"
PLANT_JSON = "plant.json"  # the plant parameters of the study's runs (other than the mass)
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
CONNECT_TIMEOUT = 5.0      # s to reach a Dask scheduler before giving up
NO_WORKERS_TIMEOUT = 30.0  # s a Dask cluster may go without workers (or scheduler) mid-study
WORKER_PROBE = "as_mil.study:__name__"  # what a Dask worker must import to run the study
MAX_ATTEMPTS = 2           # times a run may kill its local worker process, alone, before it fails
SAMPLER_SEED = 10          # the optimiser's seed: the same call proposes the same first trials
MAX_RUNS = 100_000         # runs of one study (each a task held in memory): split a larger one
POLL = 0.25                # s between looks at the runs in flight (Ctrl-C, progress, the cluster)
# Columns of study.csv: these first, then the parameters, then the figures.
KEY_COLUMNS = ["status", "filter", "scenario", "mass_kg", "seed"]
FIGURE_COLUMNS = ["effort", "transfer_time_s", "turn_ok", "misses", "failed_targets",
                  *TARGETS, "reversal_flip_directions"]
TAIL_COLUMNS = ["wall_s", "error", "measures_json"]
_SKIPPED_MEASURES = ("segments", "filter", "filter_params", "scenario", "mass_kg", "seed")


# ------------------------------------------------------------------ input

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

def run_task(case: Case) -> dict[str, Any]:
    """One run of a study, where a worker runs it (picklable, by name).

    Returns:
        {"status": "ok", "measures": run_case's measures, "wall_s"} or, for a
        run the model refuses, {"status": "failed", "error": the message}.
    """
    started = time.perf_counter()
    try:
        measures = run_case(case)
    except AsSimError as error:
        return {"status": "failed", "error": str(error), "wall_s": time.perf_counter() - started}
    return {"status": "ok", "measures": measures, "wall_s": time.perf_counter() - started}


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


# ------------------------------------------------------------------ the table

def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (dict, list)):
        return json.dumps(value, separators=(",", ":"))
    return str(value)


def flat_measures(measures: Mapping[str, Any]) -> dict[str, Any]:
    """run_case's measures one level flat (a caster's figure as ..._LF), without what
    the key columns hold."""
    out: dict[str, Any] = {}
    for key, value in measures.items():
        if key in _SKIPPED_MEASURES:
            continue
        if isinstance(value, dict):
            out.update({f"{key}_{k}": v for k, v in value.items()})
        else:
            out[key] = value
    return out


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
    return [k for k in TURN_TARGETS if figs.get(k) is not None and _violation(k, figs[k]) > 0]


def _violation(key: str, value: float) -> float:
    """How far `value` is beyond the bound of TARGETS[key] (<= 0: kept)."""
    op, bound, _ = TARGETS[key]
    return value - bound if op == "<=" else bound - value


class StudyTable:
    """study.csv: the finished runs, read at start, appended as runs finish.

    Each row goes out as one whole line in one write(2) to a file opened
    for appending: an interrupted or killed study leaves every line it
    finished; a last line cut short (a kill during that very write) is
    dropped when the table is opened again.

    Args:
        path: study.csv.
        params: the parameter columns of this study.

    Raises:
        StudyError: a file that is no study table, or one of other parameters.
        OSError: it cannot be read or written.
    """

    def __init__(self, path: str, params: list[str]):
        self.path, self.params = path, params
        self.rows: dict[Key, dict[str, str]] = {}
        self.header: list[str] = []
        self.dropped_partial = False
        #: the rows that could not be read, each in words ("line 3: ..."): left
        #: out, so that their runs are done again
        self.unreadable: list[str] = []
        if os.path.exists(path):
            self._read()
        self.fd = -1  # opened at the first row: a study that never ran one leaves no file

    def _read(self) -> None:
        with open(self.path, "rb") as f:
            data = f.read()
        if data and not data.endswith(b"\n"):
            cut = data.rfind(b"\n") + 1
            with open(self.path, "r+b") as f:
                f.truncate(cut)
            data, self.dropped_partial = data[:cut], True
        reader = csv.DictReader(io.StringIO(data.decode("utf-8")))
        self.header = list(reader.fieldnames or [])
        if not self.header:
            return
        missing = [c for c in (*KEY_COLUMNS, "measures_json") if c not in self.header]
        if missing:
            raise StudyError(f"{self.path} is no study table (it lacks the columns "
                             f"{', '.join(missing)}): give another --out")
        from path_filter.parameters import BY_NAME
        theirs = [c for c in self.header if c in BY_NAME]
        if sorted(theirs) != sorted(self.params):
            raise StudyError(f"{self.path} holds a study of the parameters {', '.join(theirs)}; "
                             f"this one has {', '.join(self.params)}: give another --out")
        for row in reader:
            problem = self._unreadable(row)
            if problem:
                self.unreadable.append(f"line {reader.line_num}: {problem}")
                continue
            self.rows[self.key(row)] = row

    def _unreadable(self, row: Mapping[Any, Any]) -> str | None:
        """What keeps a row as read from being one (a line cut short or run
        into another, a key that is no number, figures that are no JSON), or None."""
        if None in row:
            return f"{len(self.header) + len(row[None])} fields for the {len(self.header)} columns"
        empty = [c for c in self.header if row.get(c) is None]
        if empty:
            return f"{len(self.header) - len(empty)} fields for the {len(self.header)} columns"
        try:
            self.key(row)
        except ValueError as error:
            return f"its key columns do not read ({error})"
        if row["status"] == "ok":
            try:
                json.loads(row["measures_json"])
            except ValueError as error:
                return f"its measures_json is no JSON ({error})"
        return None

    def key(self, row: Mapping[str, str]) -> Key:
        """The key of a row as read."""
        params = {} if row["filter"] == "off" else {p: float(row[p]) for p in self.params}
        return key_of(row["scenario"], row["filter"], float(row["mass_kg"]), int(row["seed"]),
                      params)

    def done(self, key: Key) -> dict[str, str] | None:
        """The finished row of `key`, or None (also for a run that failed)."""
        row = self.rows.get(key)
        return row if row is not None and row["status"] == "ok" else None

    def append(self, values: Mapping[str, Any]) -> None:
        """Write one row (dict by column) as one line, with the header first on an empty file."""
        row = {k: _cell(v) for k, v in values.items()}
        if self.fd < 0:
            self.fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        if not self.header:
            self.header = [*KEY_COLUMNS, *self.params, *FIGURE_COLUMNS,
                           *[k for k in row if k not in (*KEY_COLUMNS, *self.params,
                                                         *FIGURE_COLUMNS, *TAIL_COLUMNS)],
                           *TAIL_COLUMNS]
            if os.fstat(self.fd).st_size == 0:
                writer.writerow(self.header)
        writer.writerow([row.get(c, "") for c in self.header])
        data = buf.getvalue().encode("utf-8")
        while data:  # a regular file takes it in one write; a short one goes on
            data = data[os.write(self.fd, data):]
        self.rows[self.key(row)] = row

    def compact(self) -> None:
        """Rewrite the table (atomically) with one row per run, the latest, in
        order, and every column any row has."""
        self.close()
        if not self.rows:
            return
        columns = list(self.header)
        for row in self.rows.values():
            columns += [k for k in row if k not in columns]
        tail = [c for c in TAIL_COLUMNS if c in columns]
        columns = [c for c in columns if c not in TAIL_COLUMNS] + tail
        order = sorted(self.rows, key=lambda k: (k[1] != "off", k[4], k[2], k[3]))
        with written_atomically(self.path) as tmp, open(tmp, "w", newline="",
                                                        encoding="utf-8") as f:
            writer = csv.writer(f, lineterminator="\n")
            writer.writerow(columns)
            for key in order:
                writer.writerow([self.rows[key].get(c, "") for c in columns])
        self.header = columns

    def close(self) -> None:
        """Close the file (the rows stay as written); again: nothing."""
        if self.fd >= 0:
            with contextlib.suppress(OSError):
                os.close(self.fd)
            self.fd = -1


# ------------------------------------------------------------------ where runs run

def _worker_start() -> None:
    # Ctrl-C is the study's to handle: it stops the workers itself
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class LocalPool:
    """Worker processes on this machine (forkserver: started clean, as_sim preloaded).

    Args:
        workers: how many.
    """

    def __init__(self, workers: int):
        import multiprocessing
        self.workers = self.slots = workers
        self.context = multiprocessing.get_context("forkserver")
        self.context.set_forkserver_preload(["as_mil.study"])
        self.pool = self._new()

    def _new(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(self.workers, mp_context=self.context,
                                      initializer=_worker_start)

    def submit(self, case: Case) -> cf.Future:
        """Run `case` on a worker."""
        return self.call(run_task, case)

    def call(self, function: Callable[..., Any], *args: Any) -> cf.Future:
        """`function(*args)` on a worker (both picklable: a module's function by name)."""
        return self.pool.submit(function, *args)

    def broken(self, error: BaseException) -> bool:
        """Whether `error` says a worker process died (the pool is then renewed)."""
        from concurrent.futures.process import BrokenProcessPool
        if not isinstance(error, BrokenProcessPool):
            return False
        self.close(cancel=True)
        self.pool = self._new()
        return True

    def check(self) -> None:
        """Nothing to look after: a dead worker shows as a broken pool."""

    def describe(self) -> str:
        """Where the runs run, in words."""
        return f"{self.workers} local worker process{'es' if self.workers > 1 else ''}"

    def close(self, cancel: bool = False) -> None:
        """Stop the workers; `cancel`: at once, dropping what runs."""
        processes = list(getattr(self.pool, "_processes", {}).values()) if cancel else []
        self.pool.shutdown(wait=not cancel, cancel_futures=cancel)
        for process in processes:  # a long run would otherwise finish first
            with contextlib.suppress(Exception):
                process.terminate()


class DaskPool:
    """The workers of an existing Dask cluster, through its scheduler.

    Args:
        address: tcp://HOST:PORT.

    Raises:
        StudyError: the scheduler cannot be reached within CONNECT_TIMEOUT.
    """

    def __init__(self, address: str):
        import logging
        check_dask_address(address)
        from distributed import Client
        # the client's own reports of lost connections would repeat ours (set
        # after the import, which configures distributed's logging)
        for name in ("distributed", "distributed.client", "distributed.batched",
                     "distributed.core", "distributed.comm"):
            logging.getLogger(name).setLevel(logging.CRITICAL)
        self.address = address
        done, client = _bounded(lambda: Client(address, timeout=CONNECT_TIMEOUT,
                                               set_as_default=False), CONNECT_TIMEOUT + 2.0)
        if not done:
            raise StudyError(f"the Dask scheduler at {address} did not answer within "
                             f"{CONNECT_TIMEOUT + 2.0:g} s: is it a Dask scheduler?")
        if isinstance(client, BaseException):
            raise StudyError(f"cannot reach the Dask scheduler at {address} within "
                             f"{CONNECT_TIMEOUT:g} s ({client}); is `dask scheduler` running "
                             "there, and is the address right?")
        self.client = client
        self.executor = self.client.get_executor(pure=False)
        self.unhealthy_since: float | None = None
        self.looked = 0.0
        self.probed: set[str] = set()  # the workers known to import the workspace
        try:
            self.slots = max(1, self._threads())
        except BaseException:
            self.close(cancel=True)
            raise

    def _workers(self) -> dict[str, int]:
        """{address: threads} of the cluster's workers (none without a scheduler)."""
        if self.client.status != "running":
            return {}
        done, info = _bounded(lambda: self.client.scheduler_info(n_workers=-1), 5.0)
        if not done or isinstance(info, BaseException):  # gone, or going: none to be had
            return {}
        return {address: int(w.get("nthreads", 1))
                for address, w in info.get("workers", {}).items()}

    def _threads(self) -> int:
        """The cluster's worker threads (0 without a scheduler), each new worker
        asked first whether it imports the workspace (_probe)."""
        workers = self._workers()
        new = [address for address in workers if address not in self.probed]
        if new:
            self._probe(new)
        return sum(workers.values())

    def _probe(self, workers: list[str]) -> None:
        """Ask `workers` to import the study's module (WORKER_PROBE), by name
        through the standard library, so that the question itself needs no
        workspace: a worker that cannot import it would die unpickling its
        first run, and the study would see only a cluster without workers.

        Raises:
            StudyError: naming the worker, its error and the fix.
        """
        import pkgutil
        done, answers = _bounded(lambda: self.client.run(
            pkgutil.resolve_name, WORKER_PROBE, workers=workers, on_error="return"), 30.0)
        if not done or isinstance(answers, BaseException):
            return  # a worker gone meanwhile: check() judges the cluster as it is
        for address in workers:
            answer = answers.get(address)
            if isinstance(answer, BaseException):
                raise StudyError(
                    f"the Dask worker {address} of {self.address} cannot import the workspace "
                    f"({type(answer).__name__}: {answer}), so it would die on its first run: "
                    "start every worker from a shell where the workspace is sourced, on this "
                    f"interpreter ({sys.executable}): `source devel/setup.bash && "
                    f"{os.path.join(os.path.dirname(sys.executable), 'dask')} worker "
                    f"{self.address}`")
            if answer is not None:
                self.probed.add(address)

    def submit(self, case: Case) -> cf.Future:
        """Run `case` on a worker of the cluster."""
        return self.call(run_task, case)

    def call(self, function: Callable[..., Any], *args: Any) -> cf.Future:
        """`function(*args)` on a worker of the cluster (both picklable)."""
        return self.executor.submit(function, *args)

    def broken(self, error: BaseException) -> bool:
        """The cluster retries a run whose worker died; no pool to renew."""
        return False

    def check(self) -> None:
        """Raise once the cluster has had no scheduler or no worker for NO_WORKERS_TIMEOUT.

        Raises:
            StudyError: naming the address.
        """
        if self.client.status in ("closing", "closed"):  # it gave up reconnecting
            raise StudyError(f"the Dask cluster at {self.address} lost its scheduler: the "
                             "finished runs are in study.csv; start it again and run the "
                             "study again")
        now = time.monotonic()
        if now - self.looked < 1.0:  # one question to the scheduler a second
            return
        self.looked = now
        threads = self._threads()
        healthy = threads > 0
        if healthy:
            self.unhealthy_since = None
            self.slots = threads
        elif self.unhealthy_since is None:
            self.unhealthy_since = now
        elif now - self.unhealthy_since > NO_WORKERS_TIMEOUT:
            what = ("lost its scheduler" if self.client.status != "running"
                    else "has no workers")
            raise StudyError(f"the Dask cluster at {self.address} {what} for "
                             f"{NO_WORKERS_TIMEOUT:g} s: the finished runs are in study.csv; "
                             "start workers (or the scheduler) and run the study again")

    def describe(self) -> str:
        """Where the runs run, in words."""
        return f"the Dask cluster at {self.address} ({self._threads()} worker threads)"

    def close(self, cancel: bool = False) -> None:
        """Let go of the cluster (it keeps running); `cancel`: drop what runs there."""
        with contextlib.suppress(Exception):
            self.executor.shutdown(wait=not cancel)
        with contextlib.suppress(Exception):
            self.client.close(timeout=2)


def _bounded(call: Callable[[], Any], seconds: float) -> tuple[bool, Any]:
    """`call()` in a thread of its own, given up after `seconds`: (done,
    result or the exception it raised). distributed's client can wait
    without end for a peer that accepts and never answers."""
    import threading
    box: dict[str, Any] = {}

    def run() -> None:
        try:
            box["result"] = call()
        except BaseException as error:  # handed to the caller
            box["result"] = error
    thread = threading.Thread(target=run, daemon=True, name="study-dask-call")
    thread.start()
    thread.join(seconds)
    return ("result" in box), box.get("result")


def _killed_worker(error: BaseException) -> bool:
    return type(error).__name__ == "KilledWorker"


# ------------------------------------------------------------------ what to run

class GridPlan:
    """The runs of a fixed list of parameter sets (a grid, or the settings alone)."""

    def __init__(self, tasks: list[Task]):
        self.tasks = deque(tasks)
        self.total = len(tasks)

    def more(self, room: int) -> list[Task]:
        """Up to `room` runs to start."""
        return [self.tasks.popleft() for _ in range(min(room, len(self.tasks)))]

    def finished(self, task: Task, row: Mapping[str, Any]) -> None:
        """A run's row is in the table."""

    def exhausted(self) -> bool:
        """No more runs will come."""
        return not self.tasks


class OptunaPlan:
    """The runs of an optimiser's trials: a trial is a parameter set, told
    its objectives when its last run is in; the trials already in the table
    (every run finished) count and teach the sampler first.

    Args:
        spec: the study.
        table: the study's table.
        figures: (task key) -> the run's figures, for those in the table.
    """

    def __init__(self, spec: StudySpec, table: StudyTable,
                 figures: Callable[[Mapping[str, str]], dict[str, Any] | None]):
        import optuna
        from optuna.distributions import CategoricalDistribution, FloatDistribution
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        self.spec, self.table, self.figures = spec, table, figures
        self.optuna = optuna
        self.distributions: dict[str, Any] = {}
        self.fixed: dict[str, float] = {}
        for name, (low, high, log) in SEARCH[spec.filter].items():
            values = spec.grid.get(name)
            if values is not None and len(values) == 1:
                self.fixed[name] = float(values[0])
            elif values is not None:
                self.distributions[name] = CategoricalDistribution([float(v) for v in values])
            else:
                self.distributions[name] = FloatDistribution(low, high, log=log)
        for name, values in spec.grid.items():
            if name not in SEARCH[spec.filter]:
                if len(values) == 1:
                    self.fixed[name] = float(values[0])
                else:
                    self.distributions[name] = CategoricalDistribution([float(v) for v in values])
        sampler = optuna.samplers.TPESampler(seed=SAMPLER_SEED, constant_liar=True,
                                             n_startup_trials=min(10, max(1, spec.optimize // 3)))
        self.study = optuna.create_study(directions=["minimize", "minimize"], sampler=sampler)
        # point -> (its trials: the sampler may propose a set twice, the runs to come)
        self.open: dict[Key, tuple[list[Any], set[Key]]] = {}
        self.queue: deque[Task] = deque()
        self.counted = 0  # trials that were in the table at the start
        self.asked = 0    # trials asked since
        self._resume()
        self.total = spec.optimize

    def _in_space(self, params: Mapping[str, float]) -> bool:
        from optuna.distributions import CategoricalDistribution
        for name, value in self.fixed.items():
            if params.get(name) != value:
                return False
        for name, dist in self.distributions.items():
            value = params[name]
            if isinstance(dist, CategoricalDistribution):
                if value not in dist.choices:
                    return False
            elif not dist.low <= value <= dist.high:
                return False
        return True

    def _resume(self) -> None:
        points: dict[Key, dict[str, float]] = {}
        for row in self.table.rows.values():
            if row["filter"] == self.spec.filter and row["scenario"] == self.spec.scenario:
                params = {p: float(row[p]) for p in self.spec.params}
                points.setdefault(point_key(params), params)
        settings = self.spec.values({})
        for params in points.values():
            if not self._in_space(params):
                continue
            tasks = self._tasks(params)
            rows = [self.table.done(t.key) for t in tasks]
            if all(rows) and self.counted < self.spec.optimize:
                values, constraints = self._objectives(rows)  # type: ignore[arg-type]
                trial = self.optuna.trial.create_trial(
                    params={n: params[n] for n in self.distributions},
                    distributions=self.distributions, values=values,
                    constraints=constraints)
                self.study.add_trial(trial)
                self.counted += 1
            elif any(rows):  # interrupted mid-trial: its other runs first
                self.study.enqueue_trial({n: params[n] for n in self.distributions})
        if self.counted == 0 and self._in_space(settings):
            self.study.enqueue_trial({n: settings[n] for n in self.distributions})

    def _tasks(self, params: Mapping[str, float]) -> list[Task]:
        return [task(self.spec, self.spec.filter, m, s, params)
                for m in self.spec.masses for s in self.spec.seeds]

    def _objectives(self, rows: list[Mapping[str, Any]]) -> tuple[list[float],
                                                                  dict[str, float]]:
        figs = [self.figures(r) for r in rows]
        effort = max((f["effort"] for f in figs if f and f["effort"] is not None),
                     default=math.inf)
        times = [f["transfer_time_s"] for f in figs if f]
        transfer = math.inf if None in times else max(times)
        constraints = {}
        for key in TURN_TARGETS:
            values = [f[key] for f in figs if f and f[key] is not None]
            constraints[key] = max((_violation(key, v) for v in values), default=0.0)
        return [effort, transfer], constraints

    def more(self, room: int) -> list[Task]:
        """Up to `room` runs to start; a new trial when the ones asked are all out."""
        while len(self.queue) < room and self.counted + self.asked < self.total:
            trial = self.study.ask(self.distributions)
            self.asked += 1
            params = self.spec.values({**self.fixed, **trial.params})
            point = point_key(params)
            if point in self.open:  # proposed again while its runs go on
                self.open[point][0].append(trial)
                continue
            tasks = self._tasks(params)
            todo = {t.key for t in tasks if not self.table.done(t.key)}
            self.open[point] = ([trial], todo)
            self.queue.extend(t for t in tasks if t.key in todo)
            if not todo:
                self._tell(point)
        return [self.queue.popleft() for _ in range(min(room, len(self.queue)))]

    def finished(self, task: Task, row: Mapping[str, Any]) -> None:
        """A run's row is in the table: tell its trial when its last run is in."""
        entry = self.open.get(task.point) if task.point is not None else None
        if entry is None:
            return
        entry[1].discard(task.key)
        if not entry[1]:
            self._tell(task.point)  # type: ignore[arg-type]

    def _tell(self, point: Key) -> None:
        trials, _ = self.open.pop(point)
        params = self.spec.values({**self.fixed, **trials[0].params})
        rows = [self.table.rows.get(t.key) for t in self._tasks(params)]
        for trial in trials:
            if not all(r is not None and r["status"] == "ok" for r in rows):
                self.study.tell(trial, state=self.optuna.trial.TrialState.FAIL)
                continue
            values, constraints = self._objectives(rows)  # type: ignore[arg-type]
            for name, value in constraints.items():
                trial.set_constraint(name, value)
            self.study.tell(trial, values)

    def exhausted(self) -> bool:
        """No more runs will come."""
        return not self.queue and not self.open and self.counted + self.asked >= self.total


# ------------------------------------------------------------------ the study

@dataclass
class Outcome:
    """What a study did: the runs, the failed ones, the files written."""

    runs: int = 0
    ran: int = 0
    failed: list[str] = field(default_factory=list)
    best: dict[str, Any] | None = None
    files: list[str] = field(default_factory=list)
    table: str = ""


class Study:
    """One study in its folder: the table, the runs, the summaries.

    Args:
        spec: the study.
        echo: where the study's lines go (stdout).

    Raises:
        StudyError: a bad spec, a table of another study, a folder in use.
        OSError: the folder cannot be made or written.
    """

    def __init__(self, spec: StudySpec, echo: Callable[[str], None] = print):
        spec.check()
        self.spec, self.echo = spec, echo
        if os.path.exists(spec.out) and not os.path.isdir(spec.out):
            raise StudyError(f"--out {spec.out} is a file; give a folder")
        os.makedirs(spec.out, exist_ok=True)
        self.lock = self._lock()
        self._check_plant()
        self.table = StudyTable(os.path.join(spec.out, STUDY_CSV), spec.params)
        if self.table.dropped_partial:
            echo(f"study: {STUDY_CSV}: dropped a last row cut short (the study was killed "
                 "while writing it)")
        for problem in self.table.unreadable:
            echo(f"study: {self.table.path}: {problem}: the row is left out and its run done "
                 "again")
        self.base: dict[tuple[float, int], dict[str, Any]] = {}
        for (scenario, filt, mass, seed, _), row in self.table.rows.items():
            if filt == "off" and scenario == spec.scenario and row["status"] == "ok":
                self.base[(mass, seed)] = json.loads(row["measures_json"])
        self.attempts: dict[Key, int] = {}
        self.outcome = Outcome()

    def _lock(self) -> Any:
        import fcntl
        f = open(os.path.join(self.spec.out, ".study.lock"), "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            raise StudyError(f"another study is running in {self.spec.out}: wait for it, or "
                             "give another --out") from None
        return f

    def _check_plant(self) -> None:
        """The study's plant in PLANT_JSON: a folder's runs are all of one plant
        (a study.csv without it is of the default plant).

        Raises:
            StudyError: the folder holds a study of another plant.
        """
        path = os.path.join(self.spec.out, PLANT_JSON)
        plant = {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.spec.plant.items()}
        theirs: Any = {}
        if os.path.exists(path):
            with open(path, encoding="utf-8") as f:
                theirs = json.load(f)
        elif not os.path.exists(os.path.join(self.spec.out, STUDY_CSV)):
            theirs = plant
        if theirs != plant:
            shown = ", ".join(f"{k}={v}" for k, v in theirs.items()) or "the default plant"
            raise StudyError(f"{self.spec.out} holds a study of another plant ({shown}): give "
                             "another --out")
        with written_atomically(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
            json.dump(plant, f, indent=2)

    def figures(self, row: Mapping[str, str]) -> dict[str, Any] | None:
        """A finished row's figures, from its measures beside its unfiltered run."""
        base = self.base.get((float(row["mass_kg"]), int(row["seed"])))
        if row.get("status") != "ok" or base is None:
            return None
        return figures_of(json.loads(row["measures_json"]), base)

    def run(self) -> Outcome:
        """Run what is not in the table yet, then write the summaries.

        Raises:
            StudyError: an unfiltered run failed, the Dask cluster is lost.
            KeyboardInterrupt: the finished runs are in the table.
        """
        spec = self.spec
        baselines = [task(spec, "off", m, s, {}) for m in spec.masses for s in spec.seeds]
        points = [] if spec.optimize else (spec.points() if spec.grid else [spec.values({})])
        runs = [task(spec, spec.filter, m, s, p) for p in points
                for m in spec.masses for s in spec.seeds]
        todo_base = [t for t in baselines if not self.table.done(t.key)]
        plan: GridPlan | OptunaPlan
        if spec.optimize:
            plan = OptunaPlan(spec, self.table, self.figures)
            per_trial = len(spec.masses) * len(spec.seeds)
            total = len(baselines) + spec.optimize * per_trial
            done = len(baselines) - len(todo_base) + plan.counted * per_trial
        else:
            todo = [t for t in runs if not self.table.done(t.key)]
            plan = GridPlan(todo)
            total = len(baselines) + len(runs)
            done = total - len(todo_base) - len(todo)
        self.outcome.runs = total
        if done >= total:
            self.echo(f"study: all {total} runs are in {self.table.path} already")
            pool = None
        else:
            pool = DaskPool(spec.dask) if spec.dask else LocalPool(spec.workers)
            self.echo(f"study: {total} runs ({done} in {STUDY_CSV} already) on "
                      f"{pool.describe()}")
        from tqdm import tqdm
        try:  # a terminal that does not know its size (0 x 0) would get no bar
            known = min(os.get_terminal_size(sys.stderr.fileno())) > 0
        except OSError:
            known = False
        bar = tqdm(total=total, initial=done, unit="run", file=sys.stderr, dynamic_ncols=known,
                   ncols=None if known else 100, nrows=None if known else 24,
                   disable=not spec.progress or pool is None, smoothing=0.05)
        try:
            if pool is not None:
                self._execute(pool, GridPlan(todo_base), bar)
                missing = [t for t in baselines if t.key[2:4] not in
                           {(m, s) for m, s in self.base}]
                if missing:
                    raise StudyError("the unfiltered runs failed, against which every run is "
                                     f"judged: {'; '.join(self.outcome.failed)}")
                self._execute(pool, plan, bar)
        except BaseException:
            if pool is not None:
                pool.close(cancel=True)
            bar.close()
            self.table.close()
            raise
        bar.close()
        if pool is not None:
            pool.close()
        self.table.compact()
        self.table.close()
        self._summaries(baselines)
        return self.outcome

    def _execute(self, pool: LocalPool | DaskPool, plan: GridPlan | OptunaPlan, bar) -> None:
        inflight: dict[cf.Future, Task] = {}
        suspects: deque[Task] = deque()  # in flight when a worker died: one at a time
        while True:
            while len(inflight) < 2 * pool.slots:
                if suspects:
                    if inflight:
                        break
                    batch = [suspects.popleft()]
                else:
                    batch = plan.more(2 * pool.slots - len(inflight))
                if not batch:
                    break
                for t in batch:
                    inflight[pool.submit(t.case)] = t
            if not inflight:
                if plan.exhausted() and not suspects:
                    return
                continue
            finished, _ = cf.wait(inflight, timeout=POLL, return_when=cf.FIRST_COMPLETED)
            pool.check()
            broken, alone = False, len(inflight) == 1
            for future in finished:
                t = inflight.pop(future)
                if future.cancelled():
                    suspects.append(t)  # a lost cluster's: run it again
                    continue
                error = future.exception()
                if error is None:
                    self._write(t, future.result(), plan, bar)
                elif broken or pool.broken(error):
                    broken = True
                    self.attempts[t.key] = self.attempts.get(t.key, 0) + alone
                    if self.attempts[t.key] >= MAX_ATTEMPTS:
                        self._write(t, {"status": "failed", "error": (
                            f"its worker process died {MAX_ATTEMPTS} times while running it "
                            "alone (killed, out of memory, or a crash in the model)")}, plan, bar)
                    else:
                        suspects.append(t)
                elif _killed_worker(error):
                    self._write(t, {"status": "failed", "error": (
                        "the Dask workers running it died (as often as the scheduler's "
                        "distributed.scheduler.allowed-failures allows)")}, plan, bar)
                else:
                    self._write(t, {"status": "failed",
                                    "error": f"{type(error).__name__}: {error}"}, plan, bar)
            if broken:  # every run in flight died with the pool
                suspects.extend(inflight.values())
                inflight.clear()

    def _write(self, t: Task, result: Mapping[str, Any], plan, bar) -> None:
        c = t.case
        row: dict[str, Any] = {"status": result["status"], "filter": c.filter,
                               "scenario": c.scenario, "mass_kg": float(c.mass), "seed": c.seed,
                               **{p: c.filter_params.get(p) for p in self.spec.params}}
        if result["status"] == "ok":
            measures = result["measures"]
            if c.filter == "off":
                self.base[(float(c.mass), int(c.seed))] = measures
            base = self.base[(float(c.mass), int(c.seed))]
            figs = figures_of(measures, base)
            row.update({k: figs[k] for k in FIGURE_COLUMNS})
            row.update({k: v for k, v in flat_measures(measures).items() if k not in row})
            row["measures_json"] = json.dumps(measures, separators=(",", ":"))
        else:
            row["error"] = result["error"]
            self.outcome.failed.append(f"{c.filter} {c.mass:g} kg seed {c.seed}"
                                       + (f" ({_shown(c.filter_params)})" if c.filter_params
                                          else "") + f": {result['error']}")
        row["wall_s"] = round(float(result.get("wall_s", 0.0)), 4)
        self.table.append(row)
        self.outcome.ran += 1
        plan.finished(t, self.table.rows[t.key])
        bar.update(1)

    # -------------------------------------------------------------- summaries

    def points(self) -> list[dict[str, Any]]:
        """Every parameter set of this filter in the table, with its figures over
        the study's masses and seeds (worst over them), those with every run
        finished first."""
        spec = self.spec
        want = {(float(m), int(s)) for m in spec.masses for s in spec.seeds}
        groups: dict[Key, list[Mapping[str, str]]] = {}
        for (scenario, filt, mass, seed, params), row in self.table.rows.items():
            if filt == spec.filter and scenario == spec.scenario and (mass, seed) in want:
                groups.setdefault(point_key(dict(params)), []).append(row)
        settings = point_key(spec.values({}))
        out = []
        for key, rows in groups.items():
            pairs = [(r, f) for r, f in ((r, self.figures(r)) for r in rows) if f is not None]
            figs = [f for _, f in pairs]
            point: dict[str, Any] = {"params": dict(key[4]), "runs": len(rows),
                                     "complete": len(figs) == len(want),
                                     "settings": key == settings}
            if figs:
                times = [f["transfer_time_s"] for f in figs]
                point.update(worst_of(figs))
                point["effort"] = max(f["effort"] for f in figs)
                point["transfer_time_s"] = math.inf if None in times else max(times)
                point["turn_ok"] = all(f["turn_ok"] is not False for f in figs)
                point["by_mass"] = {m: worst_of([f for r, f in pairs if float(r["mass_kg"]) == m])
                                    for m in sorted({float(r["mass_kg"]) for r, _ in pairs})}
            out.append(point)
        return out

    def _summaries(self, baselines: list[Task]) -> None:
        spec = self.spec
        points = [p for p in self.points() if p["complete"]]
        out = spec.out
        unfiltered = [self.figures(self.table.rows[t.key]) for t in baselines]
        base_figs = [f for f in unfiltered if f]
        if not points:
            self.echo("study: no parameter set has every run finished: no best.yaml")
            return
        # ties: the filter's own settings, which need no change
        best = min(points, key=lambda p: (p["misses"], p["transfer_time_s"], p["effort"],
                                          not p["settings"]))
        self.outcome.best = best
        title = (f"{spec.scenario}, {spec.filter} filter, {_listed(spec.masses)} kg, seeds "
                 f"{_listed(spec.seeds)}: {len(points)} parameter sets")
        times = [f["transfer_time_s"] for f in base_figs if f["transfer_time_s"] is not None]
        pareto_plot(points, best, max(times, default=math.inf), title,
                    os.path.join(out, PARETO_PNG), spec.varied)
        write_best_yaml(best, spec, os.path.join(out, BEST_YAML))
        rows: list[dict[str, Any]] = []
        for label, figs_by_mass in [("off", {m: worst_of([f for f, t in zip(unfiltered, baselines,
                                                                           strict=True)
                                                          if f and t.case.mass == m])
                                             for m in spec.masses}),
                                    *[(f"{spec.filter} (its settings)", p["by_mass"])
                                      for p in points if p["settings"] and p is not best],
                                    (f"{spec.filter} (best" + (": its settings)"
                                                               if best["settings"] else ")"),
                                     best["by_mass"])]:
            for mass, row in figs_by_mass.items():
                rows.append({"filter": label, "mass_kg": mass, **row})
        keys = ["filter", "mass_kg", *TARGETS, "flips_agree", "misses"]
        table = markdown_table(rows, keys)
        self.outcome.table = table
        text = (f"# Targets: {title}\n\nWorst over seeds {_listed(spec.seeds)} per mass; "
                f"best: {_shown(best['params'])}\n\n{table}")
        with written_atomically(os.path.join(out, TARGETS_MD)) as tmp, open(tmp, "w") as f:
            f.write(text)
        self.outcome.files = [os.path.join(out, n) for n in (STUDY_CSV, PARETO_PNG, BEST_YAML,
                                                              TARGETS_MD)]
        feasible = sum(1 for p in points if p["misses"] == 0)
        shown = {k: best["params"][k] for k in spec.varied} or best["params"]
        self.echo(f"study: {len(points)} parameter sets, {feasible} meeting every target; best "
                  f"(misses {best['misses']}, effort {best['effort']:.3f}, transfer time "
                  f"{best['transfer_time_s']:.3f} s): {_shown(shown)}")
        self.echo(table.rstrip())
        self.echo("study: wrote " + ", ".join(self.outcome.files))

    def close(self) -> None:
        """Release the folder."""
        self.table.close()
        self.lock.close()


def _listed(values: Iterable[Any]) -> str:
    return ",".join(f"{v:g}" for v in values)


def _shown(params: Mapping[str, float]) -> str:
    return ", ".join(f"{k}={v:.6g}" for k, v in params.items())


def run_study(spec: StudySpec, echo: Callable[[str], None] = print) -> Outcome:
    """Run `spec` (see the module's docstring) and return what it did.

    Raises:
        StudyError: a bad spec, a table of another study, an unreachable or lost
            Dask cluster, failed unfiltered runs.
        OSError: the folder cannot be written.
        KeyboardInterrupt: the finished runs are in study.csv.
    """
    study = Study(spec, echo)
    try:
        return study.run()
    finally:
        study.close()


# ------------------------------------------------------------------ outputs

def yaml_float(value: float) -> str:
    """A float as YAML 1.1 (rosparam's) reads it back as one: with a dot, and
    an exponent with its sign ("1.0e-05", not "1e-05", which is a string there)."""
    text = repr(float(value))
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    return text


def write_best_yaml(best: Mapping[str, Any], spec: StudySpec, path: str) -> None:
    """The best parameter set as rosparam YAML for path_filter_node, on top of
    config/devkit.yaml: the estimator, the filter's settings and every
    parameter of the study (written atomically)."""
    from path_filter.parameters import BY_NAME, feedback_settings
    keys = list(feedback_settings()) if spec.filter == "feedback" else []
    keys += [k for k in best["params"] if k not in keys]
    values = filter_values(CASE_FILTERS[spec.filter], best["params"])
    lines = [f"# path_filter_node settings from the tuning study in {spec.out} "
             f"({spec.filter} filter, {spec.scenario}, {_listed(spec.masses)} kg, seeds "
             f"{_listed(spec.seeds)}).",
             f"# Worst over them: effort {best['effort']:.4g} (peak-current ratio), transfer "
             f"time {best['transfer_time_s']:.4g} s, targets missed {best['misses']}.",
             "# Load it on top of devkit.yaml: rosparam load best.yaml /path_filter",
             f"estimator: {'measured' if spec.filter == 'feedback' else 'paper'}"]
    for key in keys:
        if key == "estimator":
            continue
        unit = BY_NAME[key].unit
        lines.append(f"{key}: {yaml_float(values[key])}" + (f"  # {unit}" if unit else ""))
    with written_atomically(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")


def pareto_front(points: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The points no other beats in both effort and transfer time, by transfer time."""
    front = []
    for p in points:
        beaten = any(q["effort"] <= p["effort"] and q["transfer_time_s"] <= p["transfer_time_s"]
                     and (q["effort"] < p["effort"] or q["transfer_time_s"] < p["transfer_time_s"])
                     for q in points)
        if not beaten:
            front.append(p)
    return sorted(front, key=lambda p: (p["transfer_time_s"], p["effort"]))


def pareto_plot(points: Sequence[Mapping[str, Any]], best: Mapping[str, Any], unfiltered_time: float,
                title: str, path: str, varied: Sequence[str] = ()) -> None:
    """Effort (the worst peak-current ratio) against transfer time, one point per
    parameter set: those meeting every target, those whose turn fails, the rest;
    the Pareto front, the best (its `varied` parameters named), the filter's
    settings and the unfiltered run (written atomically)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    finite = [p for p in points if math.isfinite(p["transfer_time_s"])]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    groups = [("every target met", "C2", "o", lambda p: p["misses"] == 0),
              ("turn fails", "C3", "x", lambda p: not p["turn_ok"]),
              ("other targets missed", "C1", "o", lambda p: p["misses"] > 0 and p["turn_ok"])]
    for label, color, marker, test in groups:
        chosen = [p for p in finite if test(p)]
        if chosen:
            ax.scatter([p["transfer_time_s"] for p in chosen], [p["effort"] for p in chosen],
                       c=color, marker=marker, s=22, alpha=0.8, label=f"{label} ({len(chosen)})")
    front = pareto_front(finite)
    if front:
        ax.step([p["transfer_time_s"] for p in front], [p["effort"] for p in front], "k-",
                where="post", lw=0.8, alpha=0.6, label="Pareto front")
    for p in finite:
        if p["settings"]:
            ax.scatter([p["transfer_time_s"]], [p["effort"]], s=90, facecolors="none",
                       edgecolors="C0", linewidths=1.5, label="the filter's settings")
    if math.isfinite(best["transfer_time_s"]):
        ax.scatter([best["transfer_time_s"]], [best["effort"]], marker="*", s=220, c="gold",
                   edgecolors="k", zorder=5,
                   label="best: " + _shown({k: best["params"][k] for k in varied}
                                           or best["params"]))
    if math.isfinite(unfiltered_time):
        ax.scatter([unfiltered_time], [1.0], marker="D", c="k", s=40,
                   label="no filter (the masses where it reaches every command)")
    ax.set_xlabel("transfer time, s (worst over masses and seeds: the sum of the segments' "
                  "times to reach the command)", fontsize=8)
    ax.set_ylabel("effort: worst peak-current ratio over the segments\n(against the "
                  "unfiltered run of the same mass and seed)", fontsize=8)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="best")
    fig.tight_layout()
    try:
        with written_atomically(path) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
    finally:
        plt.close(fig)
