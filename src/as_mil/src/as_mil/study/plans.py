"""What a study runs, and in which order: :class:`GridPlan`, the runs of a
fixed list of parameter sets (a grid, or the filter's settings alone), and
:class:`OptunaPlan`, the runs of an optimiser's trials (two objectives, both
minimised over the masses and seeds, the turn's success as constraints),
resumed from the trials already in the table. A plan hands out runs as room
frees up (``more``), hears of each finished one (``finished``) and says when
no more will come (``exhausted``)."""
from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping
from typing import Any, Protocol

from .spec import SEARCH, TURN_TARGETS, Key, StudySpec, Task, point_key, task, violation
from .table import StudyTable

SAMPLER_SEED = 10          # the optimiser's seed: the same call proposes the same first trials


class Plan(Protocol):
    """What :func:`~as_mil.study.executors.execute` asks of a plan."""

    def more(self, room: int) -> list[Task]:
        """Up to `room` runs to start."""

    def finished(self, task: Task, row: Mapping[str, Any]) -> None:
        """A run's row is in the table."""

    def exhausted(self) -> bool:
        """No more runs will come."""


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
            constraints[key] = max((violation(key, v) for v in values), default=0.0)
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
