"""The calibration's throughput (issue 18): replays per second of S_FIELD
runs (the measured runs of three MiL-made truth bags: 200 kg without and with
the paper's filter, 250 kg) in this process, on 2 local worker processes and
on a local Dask cluster (a scheduler and two one-thread workers as processes
of their own), and the wall time of the whole calibration of the three bags
from the default plant on this machine's cores. Issue 18's goal: three
S_FIELD bags calibrated in 5 minutes or less on 2 cores.
"""
from __future__ import annotations

import os
import sys
import time

import numpy as np

GOAL_S = 300.0
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests",
                                "as_mil"))


def runs():
    from milbags import truth_bag

    from as_mil.measured import measured_run
    from as_sim import PlantParams
    bags = [truth_bag("S_FIELD", 200.0, seed=2), truth_bag("S_FIELD", 200.0, seed=3,
                                                          filtered=True),
            truth_bag("S_FIELD", 250.0, seed=4)]
    return [measured_run(b, PlantParams()) for b in bags]


def rate(measured, pool, points: int) -> float:
    from as_mil.fit import FITTABLE, Parametrisation, Replayer
    from as_sim import PlantParams
    par = Parametrisation(FITTABLE, PlantParams())
    rng = np.random.default_rng(1)
    xs = [np.clip(rng.normal(0.0, 0.1, len(FITTABLE)), 0.001, None) for _ in range(points)]
    rep = Replayer(measured, par, pool)
    rep.models([np.full(len(FITTABLE), 0.5)])  # the workers started and warm: not timed
    ran = rep.ran
    started = time.perf_counter()
    rep.models(xs)
    return (rep.ran - ran) / (time.perf_counter() - started)


def run(quick: bool = False) -> dict:
    from as_mil.fit import FITTABLE, Fit, Replayer, make_pool
    from as_sim import PlantParams
    from daskharness import DaskCluster
    measured = runs()
    points = 4 if quick else 12  # x 3 runs
    out: dict = {"runs": [r.name for r in measured], "replays_per_measurement":
                 points * len(measured), "cores": os.cpu_count() or 1}
    rates = {}
    for label, workers in (("this_process", 1), ("local_2_workers", 2)):
        pool = make_pool(workers, None)
        try:
            rates[label] = round(rate(measured, pool, points), 2)
        finally:
            pool.close()
    with DaskCluster(workers=2) as cluster:
        pool = make_pool(1, cluster.address)
        try:
            rates["dask_local_cluster_2_workers"] = round(rate(measured, pool, points), 2)
        finally:
            pool.close()
    out["replays_per_s"] = rates
    if quick:
        return out
    workers = os.cpu_count() or 1
    pool = make_pool(workers, None)
    try:
        started = time.perf_counter()
        result = Fit(measured, FITTABLE, PlantParams(),
                     lambda subset, par, seed: Replayer(subset, par, pool, None, seed)).run()
        wall = time.perf_counter() - started
    finally:
        pool.close()
    out["calibration_3_S_FIELD_bags"] = {
        "wall_s": round(wall, 1), "replays": result.ran, "workers": workers,
        "determined": [p.name for p in result.parameters if p.determined]}
    out[f"goal_within_{GOAL_S:g}_s"] = bool(wall <= GOAL_S)
    return out
