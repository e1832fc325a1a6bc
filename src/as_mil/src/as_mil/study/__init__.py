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

Its parts, by concern: :mod:`.spec` (what a study and a run are, the
parameters, the objectives), :mod:`.plans` (the grid, the optimiser's
trials), :mod:`.executors` (local worker processes, a Dask cluster),
:mod:`.table` (study.csv: the rows, resuming), :mod:`.results` (the best set,
the Pareto front and plot, best.yaml, targets.md) and :mod:`.runner` (one
study in its folder). Light on purpose: importing the package imports none
of them; each name below is its module's own on first use.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from node_kit.lazy import lazy_exports

if TYPE_CHECKING:  # the names for type checkers; at run time each is imported on first use
    from .executors import DaskPool, LocalPool
    from .results import Outcome, yaml_float
    from .runner import Study, run_study
    from .spec import FILTERS, SEARCH, StudySpec, check_dask_address, grid_values, numbers

_HOMES = {  # each name the package exports: the module that defines it
    "FILTERS": "spec",
    "SEARCH": "spec",
    "StudySpec": "spec",
    "check_dask_address": "spec",
    "grid_values": "spec",
    "numbers": "spec",
    "Study": "runner",
    "run_study": "runner",
    "Outcome": "results",
    "yaml_float": "results",
    "LocalPool": "executors",
    "DaskPool": "executors",
}
__all__ = list(_HOMES)
__getattr__, __dir__ = lazy_exports(__name__, _HOMES)
