"""DevKit model: real-time factor of the MiL model and the simulator node's CPU share.

1. Real-time factor of S_TURN at 250 kg, one core, 1 ms step: the plant
   alone (rigid, and compliant: elastic drive trains and the load transfer
   on, issue 12 asks >= 50x), and with the Path Filter (Python reference,
   and the FMU).
2. CPU share of one core used by engine_sim_node in real time (1 kHz plant,
   engine data at 100 Hz), from /proc over 10 s.
"""
from __future__ import annotations

import pathlib
from typing import Any

ROOT = pathlib.Path(__file__).resolve().parents[1]


def rtf(filter_kind: str, repeats: int, **model: Any) -> float:
    from as_core.profiles import scenario
    from as_sim import PlantParams
    from as_sim.mil import run_mil
    best = 0.0
    for _ in range(repeats):
        run = run_mil(scenario("S_TURN"), PlantParams(m=250, **model), filter_kind)
        best = max(best, run.real_time_factor)
    return best


def node_cpu_share(seconds: float) -> float:
    from procstat import node_cpu_share as share
    return share([str(ROOT / "devel/lib/as_sim/engine_sim_node"), "__name:=bench_engine_sim"],
                 seconds)


def run(quick: bool = False) -> dict:
    repeats = 1 if quick else 3
    rigid = rtf("off", repeats)
    compliant = rtf("off", repeats, compliance=1, load_transfer=1)
    return {
        "scenario": "S_TURN, 250 kg, h = 1 ms, 13 s simulated",
        "real_time_factor_plant": round(rigid, 1),
        "real_time_factor_plant_compliant": round(compliant, 1),
        "compliant_over_rigid": round(compliant / rigid, 3),
        "real_time_factor_with_reference_filter": round(rtf("reference", repeats), 1),
        "real_time_factor_with_fmu_filter": round(rtf("fmu", repeats), 1),
        "engine_sim_node_cpu_share_of_one_core_real_time_1kHz":
            round(node_cpu_share(3.0 if quick else 10.0), 4),
    }
