"""The DevKit launch in lockstep, as fast as the nodes go (real_time_factor 0):
simulated seconds per wall second of each pipeline, a ratio to real time.

Each pipeline is one `scripts/run_launch.py launch/devkit.launch` of S_FIELD
at 200 kg (S_TURN with --quick) under a roscore of its own. Two figures per
pipeline: the factor while time runs (from the clock master's "lockstep
with" line to its "time ends" line, both stamped with wall time by rospy),
and the whole launch's wall time, start-up and shut-down included.
"""
from __future__ import annotations

import os
import pathlib
import re
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
PIPELINES = {"sim_no_filter": ["path_filter:=false"], "sim_paper_filter": ["path_filter:=true"],
             "sim_feedback_filter": ["path_filter:=feedback"],
             "fmu_paper_filter": ["plant:=fmu", "path_filter:=true"]}
# rospy's log line: [INFO] [<wall s>, <simulated s>]: <text>
LINE = re.compile(r"\[INFO\] \[(\d+\.\d+), (\d+\.\d+)\]: (.*)")


def one_run(args: list[str], profile: str) -> dict:
    """One launch: its factor while time ran and its whole wall time."""
    from rosharness import free_port
    with tempfile.TemporaryDirectory() as out:
        port = free_port()
        env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1",
                   ROS_HOSTNAME="127.0.0.1", ROS_HOME=f"{out}/ros_home")
        started = time.monotonic()
        done = subprocess.run([sys.executable, str(ROOT / "scripts/run_launch.py"), "--done-by",
                               "manual_input", "-p", str(port), str(ROOT / "launch/devkit.launch"),
                               f"bag_dir:={out}", f"profile:={profile}", "real_time_factor:=0",
                               *args], env=env, capture_output=True, text=True, timeout=600)
        wall = time.monotonic() - started
    if done.returncode != 0:
        raise RuntimeError(f"the launch {args} ended with {done.returncode}: {done.stderr[-2000:]}")
    first = last = None
    for match in LINE.finditer(done.stdout + done.stderr):
        wall_s, sim_s, text = float(match[1]), float(match[2]), match[3]
        if "lockstep with" in text:
            first = (wall_s, sim_s)
        elif "time ends at" in text:
            last = (wall_s, sim_s)
    if first is None or last is None:
        raise RuntimeError(f"the launch {args} did not say when time ran")
    simulated, ticking = last[1] - first[1], last[0] - first[0]
    return {"simulated_s": round(simulated, 3), "ticking_wall_s": round(ticking, 3),
            "factor": round(simulated / ticking, 2), "launch_wall_s": round(wall, 2)}


def run(quick: bool = False) -> dict:
    profile = "S_TURN" if quick else "S_FIELD"
    result: dict = {"profile": profile, "mass_kg": 200, "cores": os.cpu_count()}
    for name, args in PIPELINES.items():
        result[name] = one_run(args, profile)
    result["slowest_factor"] = min(r["factor"] for r in result.values() if isinstance(r, dict))
    return result
