"""Bag analysis throughput and the main job's wall time.

1. Messages per second of read_bag (the analysis' reader: arrays of every
   DevKit topic) on a one-hour bag made here, against a plain rosbags loop
   that reads and deserialises every message of the same bag, in one run.
2. Wall time of the README's main job (scripts/demo.sh) without the set-up.
"""
from __future__ import annotations

import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def make_bag(path: pathlib.Path, seconds: float) -> int:
    """A DevKit-like bag: /velDes, /velDesFil and /engine_data at 100 Hz."""
    sys.path.insert(0, str(ROOT / "tests" / "devkit_analysis"))
    from rosbags.rosbag1 import Writer
    from synthetic import TS, engine, twist
    n = 0
    with Writer(path) as w:
        conns = [w.add_connection(t, "geometry_msgs/msg/TwistStamped", typestore=TS)
                 for t in ("/velDes", "/velDesFil")]
        eng = w.add_connection("/engine_data", "as_sim/msg/EngineData", typestore=TS)
        # serialise one message of each kind and vary only the stamp bytes: the
        # benchmark measures reading, not writing
        for k in range(int(seconds * 100)):
            t = k * 0.01
            ns = round(t * 1e9)
            data = TS.serialize_ros1(twist(t, 0.3, -0.1), "geometry_msgs/msg/TwistStamped")
            for c in conns:
                w.write(c, ns, data)
            w.write(eng, ns, TS.serialize_ros1(engine(t, (500.0, 520.0), (3.0, 3.2), (1.3, 1.4)),
                                               "as_sim/msg/EngineData"))
            n += 3
    return n


def plain_rosbags(path: pathlib.Path) -> float:
    from rosbags.highlevel import AnyReader

    from devkit_analysis.bagio import typestore
    started = time.perf_counter()
    with AnyReader([path], default_typestore=typestore()) as reader:
        for conn, _, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
    return time.perf_counter() - started


def ours(path: pathlib.Path) -> float:
    from devkit_analysis.bagio import read_bag
    started = time.perf_counter()
    read_bag(str(path))
    return time.perf_counter() - started


def main_job_seconds() -> float:
    started = time.perf_counter()
    subprocess.run(["bash", str(ROOT / "scripts/demo.sh")], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - started


def run(quick: bool = False) -> dict:
    seconds = 360.0 if quick else 3600.0
    with tempfile.TemporaryDirectory() as tmp:
        bag = pathlib.Path(tmp) / "hour.bag"
        n = make_bag(bag, seconds)
        plain = min(plain_rosbags(bag) for _ in range(2))
        mine = min(ours(bag) for _ in range(2))
        size = os.path.getsize(bag)
    result = {
        "bag_seconds": seconds, "messages": n, "bag_MB": round(size / 1e6, 1),
        "analysis_reader_msgs_per_s": round(n / mine),
        "plain_rosbags_msgs_per_s": round(n / plain),
        "analysis_over_plain_speed_ratio": round(plain / mine, 3),
    }
    if not quick:
        result["main_job_wall_time_s"] = round(main_job_seconds(), 1)
    return result
