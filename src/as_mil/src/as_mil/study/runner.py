"""One tuning study in its folder (:class:`Study`, :func:`run_study`): the
folder's lock and plant, the table read back, the unfiltered runs first
(every ratio is against them), then the plan's runs on the executor, each
row appended as it finishes, and the summaries at the end."""
from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable, Mapping
from typing import Any

from ..errors import StudyError
from ..outputs import written_atomically
from . import executors
from .plans import GridPlan, OptunaPlan, Plan
from .results import Outcome, shown, write_summaries
from .spec import Key, StudySpec, Task, figures_of, task
from .table import FIGURE_COLUMNS, STUDY_CSV, StudyTable, flat_measures

PLANT_JSON = "plant.json"  # the plant parameters of the study's runs (other than the mass)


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
            pool = (executors.DaskPool(spec.dask) if spec.dask
                    else executors.LocalPool(spec.workers))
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
        write_summaries(spec, self.table.rows, self.figures, baselines, self.outcome, self.echo)
        return self.outcome

    def _execute(self, pool: executors.LocalPool | executors.DaskPool, plan: Plan, bar) -> None:
        executors.execute(pool, plan, lambda t, result: self._write(t, result, plan, bar),
                          self.attempts)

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
                                       + (f" ({shown(c.filter_params)})" if c.filter_params
                                          else "") + f": {result['error']}")
        row["wall_s"] = round(float(result.get("wall_s", 0.0)), 4)
        self.table.append(row)
        self.outcome.ran += 1
        plan.finished(t, self.table.rows[t.key])
        bar.update(1)

    def close(self) -> None:
        """Release the folder."""
        self.table.close()
        self.lock.close()


def run_study(spec: StudySpec, echo: Callable[[str], None] = print) -> Outcome:
    """Run `spec` (see as_mil.study) and return what it did.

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

