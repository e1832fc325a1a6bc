"""The tuning study's throughput (issue 10): runs per second of S_FIELD
studies of the feedback filter, each in a fresh folder, on 1 and 2 local
worker processes and on a local Dask cluster (a scheduler and two
one-thread workers started as processes of their own), and the wall time of
a study of 500 runs or more on this machine's cores. Issue 10's goal: 500
S_FIELD runs in 5 minutes or less on 2 cores.
"""
from __future__ import annotations

import os
import tempfile
import time

GOAL_S = 300.0
MASSES = (150.0, 200.0, 250.0)


def grid(points: int) -> dict[str, list[float]]:
    """`points` parameter sets: torque_share x lead_angle, all within range."""
    shares = [0.25 + 0.05 * i for i in range(7)]
    angles = [0.3 + 0.1 * i for i in range(max(1, -(-points // len(shares))))]
    return {"torque_share": [round(s, 3) for s in shares],
            "lead_angle": [round(a, 3) for a in angles]}


def study(seeds: tuple[int, ...], points: int, **where) -> tuple[int, float]:
    from as_mil.study import StudySpec, run_study
    with tempfile.TemporaryDirectory(prefix="bench_study_") as out:
        spec = StudySpec(out=out, masses=MASSES, seeds=seeds, filter="feedback",
                         grid=grid(points), **where)
        started = time.perf_counter()
        outcome = run_study(spec, echo=lambda line: None)
        wall = time.perf_counter() - started
    assert not outcome.failed, outcome.failed[:3]
    return outcome.runs, wall


def run(quick: bool = False) -> dict:
    from daskharness import DaskCluster
    seeds = (1, 2) if quick else (1, 2, 3, 4)
    cores = os.cpu_count() or 1
    out: dict = {"scenario": "S_FIELD", "filter": "feedback", "masses_kg": list(MASSES),
                 "cores": cores}
    small = 7 if quick else 21       # x 3 masses x 2 seeds: 48 or 132 runs
    rates = {}
    for label, where in (("local_1_worker", {"workers": 1}),
                         ("local_2_workers", {"workers": 2})):
        runs, wall = study((1, 2), small, **where)
        rates[label] = round(runs / wall, 2)
    with DaskCluster(workers=2) as cluster:
        runs, wall = study((1, 2), small, dask=cluster.address)
        rates["dask_local_cluster_2_workers"] = round(runs / wall, 2)
    out["throughput_runs_per_s"] = rates
    out["runs_per_throughput_study"] = runs
    out["speedup_2_over_1_local_workers"] = round(rates["local_2_workers"]
                                                  / rates["local_1_worker"], 2)
    out["dask_over_local_2_workers"] = round(rates["dask_local_cluster_2_workers"]
                                             / rates["local_2_workers"], 2)
    runs, wall = study(seeds, 14 if quick else 42, workers=cores)
    out["big_study"] = {"runs": runs, "wall_s": round(wall, 1),
                        "runs_per_s": round(runs / wall, 2), "workers": cores}
    # (--quick runs fewer than 500: the goal is then not shown to be met)
    out[f"goal_500_runs_within_{GOAL_S:g}_s"] = bool(runs >= 500 and wall <= GOAL_S)
    return out
