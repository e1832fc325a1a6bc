"""DevKit model: real-time factor of the MiL model and the simulator node's CPU share.

1. Real-time factor of S_TURN at 250 kg and S_FIELD at 200 kg, one core, 1 ms
   step: the plant alone (rigid, and compliant: elastic drive trains and the
   load transfer on, issue 12 asks >= 50x), with PathFilter.fmu in the loop
   (the paper's filter and the feedback filter; the steps in C, the FMU's own
   functions handed over), the same FMUs through the Python loop (the cost
   the C loop saves), and the Python reference filters. Issue 10's goal: the
   FMU filter in the loop at 100x real time or more.
2. CPU share of one core used by engine_sim_node in real time (1 kHz plant,
   engine data at 100 Hz), from /proc over 10 s.
"""
from __future__ import annotations

import pathlib
from typing import Any

ROOT = pathlib.Path(__file__).resolve().parents[1]
GOAL = 100.0  # issue 10: MiL with the FMU filter in the loop, times real time, one core


def rtf(name: str, mass: float, filter_kind: str, repeats: int, loop: str = "c",
        **model: Any) -> float:
    from as_core.profiles import scenario
    from as_mil.mil import run_mil
    from as_sim import PlantParams
    best = 0.0
    for _ in range(repeats):
        run = run_mil(scenario(name), PlantParams(m=mass, **model), filter_kind, loop=loop)
        best = max(best, run.real_time_factor)
    return best


def node_cpu_share(seconds: float) -> float:
    from procstat import node_cpu_share as share
    return share([str(ROOT / "devel/lib/as_sim/engine_sim_node"), "__name:=bench_engine_sim"],
                 seconds)


def run(quick: bool = False) -> dict:
    repeats = 1 if quick else 3
    out: dict = {"step_s": 0.001, "repeats_best_of": repeats}
    for name, mass in (("S_TURN", 250.0), ("S_FIELD", 200.0)):
        key = f"{name}_{mass:g}kg"
        figures = {
            "plant": rtf(name, mass, "off", repeats),
            "paper_fmu": rtf(name, mass, "fmu", repeats),
            "feedback_fmu": rtf(name, mass, "feedback", repeats),
            "paper_fmu_python_loop": rtf(name, mass, "fmu", 1, loop="python"),
            "feedback_fmu_python_loop": rtf(name, mass, "feedback", 1, loop="python"),
            "paper_reference": rtf(name, mass, "reference", 1),
            "feedback_reference": rtf(name, mass, "feedback-reference", 1),
        }
        if name == "S_TURN":
            figures["plant_compliant"] = rtf(name, mass, "off", repeats, compliance=1,
                                             load_transfer=1)
        out[f"real_time_factor_{key}"] = {k: round(float(v), 1) for k, v in figures.items()}
        out[f"c_loop_over_python_loop_feedback_fmu_{key}"] = round(
            figures["feedback_fmu"] / figures["feedback_fmu_python_loop"], 2)
        out[f"goal_fmu_in_the_loop_ge_{GOAL:g}x_{key}"] = \
            bool(min(figures["paper_fmu"], figures["feedback_fmu"]) >= GOAL)
    out["engine_sim_node_cpu_share_of_one_core_real_time_1kHz"] = \
        round(node_cpu_share(3.0 if quick else 10.0), 4)
    return out
