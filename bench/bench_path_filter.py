"""Path Filter: node latency against a plain relay, and filter throughput.

1. Latency from a /velDes publish to the matching /velDesFil receipt at
   100 Hz for 30 s each (median, p99): path_filter_node against a plain
   rospy relay (relay_node.py), both running at once under one roscore and
   probed in alternating chunks. The probe's commands come in runs of
   equal values (2 s and 3 s segments), as a held joystick or a tracker at
   constant speed sends them; the node does not feed a repeated held command
   to the FMU again, so a command that changes every time costs it more
   (about 0.05 of the ratio, measured before that skip).
2. Filter steps per second: PathFilter.fmu through FMIAdapter (inputs set
   each 1 ms step, outputs read) against the Python reference.
"""
from __future__ import annotations

import pathlib
import sys
import time
from typing import Any

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
FMU = str(ROOT / "devel/share/path_filter/PathFilter.fmu")


class LatencyProbe:
    """Publishes numbered TwistStamped on /<tag>/velDes and times the answers
    on /<tag>/velDesFil (frame_id carries the number: both nodes keep it)."""

    def __init__(self, tag: str):
        import rospy
        from geometry_msgs.msg import TwistStamped

        from rosharness import Collector, wait_for
        self.out = Collector(f"/{tag}/velDesFil", TwistStamped, tcp_nodelay=True)
        self.pub = rospy.Publisher(f"/{tag}/velDes", TwistStamped, queue_size=10)
        wait_for(lambda: self.pub.get_num_connections() > 0, 30.0, what=f"{tag} subscribing")
        self.out.wait_connected(30.0)
        self.msg = TwistStamped()
        self.sent: list[float] = []

    def send(self, seconds: float, rate: float) -> None:
        import rospy
        period, next_t = 1.0 / rate, time.monotonic()
        for _ in range(int(seconds * rate)):
            k = len(self.sent)
            self.msg.header.stamp = rospy.Time.now()
            self.msg.header.frame_id = str(k)
            self.msg.twist.linear.x = 0.3 if (k // 200) % 2 else 0.0   # 2 s on, 2 s off
            self.msg.twist.angular.z = -0.5 if (k // 300) % 2 else 0.0
            self.sent.append(time.monotonic())
            self.pub.publish(self.msg)
            next_t += period
            time.sleep(max(0.0, next_t - time.monotonic()))

    def stats(self) -> dict:
        received: dict[Any, Any] = {}
        for t, m in self.out.messages:
            received.setdefault(int(m.header.frame_id), t)
        lat = np.array([received[k] - s for k, s in enumerate(self.sent) if k in received]) * 1e3
        return {"median_ms": round(float(np.median(lat)), 3),
                "p99_ms": round(float(np.percentile(lat, 99)), 3),
                "max_ms": round(float(lat.max()), 3),
                "messages": len(self.sent), "lost": len(self.sent) - len(lat)}


def latencies(master, seconds: float, rate: float = 100.0) -> dict:
    """Both nodes run at once; they are probed in alternating 2.5 s chunks, so
    that both meet the same machine (this VM stalls now and then)."""
    from rosharness import Node
    relay_cmd = [sys.executable, str(ROOT / "bench/relay_node.py"), "__name:=relay",
                 "velDes:=/relay/velDes", "velDesFil:=/relay/velDesFil"]
    filter_cmd = ["rosrun", "path_filter", "path_filter_node", "__name:=PathFilter",
                  "velDes:=/filter/velDes", "velDesFil:=/filter/velDesFil"]
    with Node(master, relay_cmd), Node(master, filter_cmd):
        probes = {"relay": LatencyProbe("relay"), "path_filter_node": LatencyProbe("filter")}
        time.sleep(1.0)
        chunk = 2.5
        for _ in range(int(seconds / chunk)):
            for probe in probes.values():
                probe.send(chunk, rate)
        time.sleep(1.0)
        return {name: probe.stats() for name, probe in probes.items()}


def throughput(n: int) -> tuple[float, float]:
    from fmi_adapter import FMIAdapter
    from path_filter import PathFilter
    h = 0.001
    with FMIAdapter(FMU, h) as a:
        a.exit_initialization_mode(0.0)
        started = time.perf_counter()
        for k in range(1, n + 1):
            t = k * h
            a.set_input_value("v_des", t, 0.3)
            a.set_input_value("w_des", t, -0.5)
            a.do_steps_until(t)
            a.get_output_value("v_fil")
            a.get_output_value("w_fil")
        fmu = n / (time.perf_counter() - started)
    f = PathFilter()
    started = time.perf_counter()
    for _ in range(n):
        f.set_inputs(0.3, -0.5)
        f.outputs()
        f.do_step(h)
    ref = n / (time.perf_counter() - started)
    return fmu, ref


def run(quick: bool = False) -> dict:
    import rospy

    from rosharness import RosMaster
    seconds = 5.0 if quick else 30.0
    fmu, ref = throughput(20_000 if quick else 200_000)
    with RosMaster() as master:
        import os
        os.environ.update(master.env)
        rospy.init_node("bench_path_filter", anonymous=True, disable_signals=True)
        result = latencies(master, seconds)
        relay, node = result["relay"], result["path_filter_node"]
    return {
        "latency_rate_hz": 100, "latency_seconds": seconds,
        "relay": relay, "path_filter_node": node,
        "median_ratio_node_over_relay": round(node["median_ms"] / relay["median_ms"], 3),
        "fmu_steps_per_s_through_FMIAdapter": round(fmu),
        "python_reference_steps_per_s": round(ref),
        "fmu_over_reference_speed_ratio": round(fmu / ref, 2),
    }
