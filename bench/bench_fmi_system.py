"""The DevKit as two FMUs in one node against the two nodes doing the same work.

1. CPU share of one core, from /proc over the same wall-time window, of
   (a) fmi_adapter_node running PathFilter.fmu -> DevKitPlant.fmu as one
       system at 1 ms steps (as_mil/config/devkit_system.yaml), /velDes in,
       /velDesFil, /engine_data, /measured_velocity and /sim_truth out at
       100 Hz (devkit_fmu_*.yaml), and
   (b) path_filter_node (PathFilter.fmu, /velDesFil per command) plus
       engine_sim_node (the plant at 1 ms, the same topics and /sim_odom at
       100 Hz),
   all under one roscore at once, in real time, fed by one 100 Hz command
   stream of S_TURN (each pipeline on topics of its own), with every output
   subscribed to, so that each message is built, serialised and sent.
2. In-process cost of a 1 ms step: FMISystem's lockstep of the two FMUs
   against as_sim.Plant.step plus FMIAdapter stepping PathFilter.fmu.
"""
from __future__ import annotations

import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIG = ROOT / "src/as_mil/config"  # the system of the two FMUs (as_mil)
PLANT_CONFIG = ROOT / "src/as_sim/config"  # the plant's topics (as_sim)
TOPICS = ("velDesFil", "engine_data", "measured_velocity", "sim_truth")


def _yaml(name: str, folder: pathlib.Path = CONFIG) -> dict:
    import yaml
    return yaml.safe_load((folder / name).read_text())


def _feed(pubs: list, seconds: float, rate: float = 100.0) -> None:
    """S_TURN's commands, over and over, on every publisher at `rate`."""
    import rospy
    from geometry_msgs.msg import TwistStamped

    from as_core.profiles import scenario
    profile = scenario("S_TURN")
    msg = TwistStamped()
    period, start = 1.0 / rate, time.monotonic()
    for k in range(int(seconds * rate)):
        msg.header.stamp = rospy.Time.now()
        msg.twist.linear.x, msg.twist.angular.z = profile.command((k * period) % profile.duration)
        for pub in pubs:
            pub.publish(msg)
        time.sleep(max(0.0, start + (k + 1) * period - time.monotonic()))


def cpu_shares(seconds: float, settle: float = 5.0) -> dict:
    """The CPU shares of the three nodes over one window, with their inputs fed."""
    import os

    import rospy
    from geometry_msgs.msg import TwistStamped

    from procstat import cpu_seconds
    from rosharness import Collector, Node, RosMaster, wait_for
    with RosMaster() as master:
        os.environ.update(master.env)
        rospy.init_node("bench_fmi_system", anonymous=True, disable_signals=True)
        rospy.set_param("/fmus/system", _yaml("devkit_system.yaml"))
        for name, folder in (("devkit_fmu_io.yaml", CONFIG),
                             ("devkit_fmu_plant_outputs.yaml", PLANT_CONFIG)):
            for key, value in _yaml(name, folder).items():
                rospy.set_param(f"/fmus/{key}", {**rospy.get_param(f"/fmus/{key}", {}), **value})
        a = [f"{t}:=/a/{t}" for t in ("velDes",) + TOPICS]
        commands = {
            "fmi_adapter_node": ["rosrun", "fmi_adapter", "fmi_adapter_node", "__name:=fmus",
                                 "_interpolate_input:=false", "_update_period:=0.01", *a],
            "path_filter_node": ["rosrun", "path_filter", "path_filter_node",
                                 "__name:=PathFilter", "velDes:=/b/velDes",
                                 "velDesFil:=/b/velDesFil"],
            "engine_sim_node": ["rosrun", "as_sim", "engine_sim_node", "__name:=engine_sim",
                                "velDes:=/b/velDesFil", "engine_data:=/b/engine_data",
                                "measured_velocity:=/b/measured_velocity",
                                "sim_truth:=/b/sim_truth", "sim_odom:=/b/sim_odom"],
        }
        from as_sim.msg import CasterTruth, EngineData
        types = {"velDesFil": TwistStamped, "engine_data": EngineData,
                 "measured_velocity": TwistStamped, "sim_truth": CasterTruth}
        nodes = {name: Node(master, cmd) for name, cmd in commands.items()}
        try:
            collectors = [Collector(f"/{side}/{t}", types[t]) for side in ("a", "b")
                          for t in TOPICS]
            pubs = [rospy.Publisher(f"/{side}/velDes", TwistStamped, queue_size=10)
                    for side in ("a", "b")]
            for pub in pubs:
                wait_for(lambda pub=pub: pub.get_num_connections() > 0, 60.0,
                         what=f"a subscriber of {pub.resolved_name}")
            for c in collectors:
                c.wait_connected(60.0)
            _feed(pubs, settle)
            pids = {name: node.process.pid for name, node in nodes.items()}
            c0, t0 = {n: cpu_seconds(p) for n, p in pids.items()}, time.monotonic()
            received0 = [len(c.messages) for c in collectors]
            _feed(pubs, seconds)
            c1, t1 = {n: cpu_seconds(p) for n, p in pids.items()}, time.monotonic()
            rates = {c.sub.resolved_name: round((len(c.messages) - n0) / (t1 - t0), 1)
                     for c, n0 in zip(collectors, received0, strict=True)}
            for c in collectors:
                c.close()
        finally:
            for node in nodes.values():
                node.stop()
        shares = {n: round((c1[n] - c0[n]) / (t1 - t0), 4) for n in pids}
        return {"cpu_share": shares, "received_hz": rates}


def step_costs(n: int) -> dict:
    """Microseconds per 1 ms step: the system of two FMUs, and the two faces apart."""
    from as_sim import Plant
    from fmi_adapter import FMIAdapter
    from fmi_adapter.system import FMISystem
    from fmi_adapter.system_description import read_system
    with FMISystem(read_system(str(CONFIG / "devkit_system.yaml")),
                   interpolate_input=False) as s:
        s.exit_initialization_mode(0.0)
        s.input_setter("filter.v_des", "filter.w_des")(0.0, 0.3, 0.0)
        started = time.perf_counter()
        s.do_steps_until(n * 0.001)
        system = (time.perf_counter() - started) / n * 1e6
    plant = Plant()
    with FMIAdapter(str(ROOT / "devel/share/path_filter/PathFilter.fmu"), 0.001,
                    interpolate_input=False) as f:
        f.exit_initialization_mode(0.0)
        f.set_input_values(0.0, {"v_des": 0.3, "w_des": 0.0})
        read = f.output_reader("v_fil", "w_fil")
        started = time.perf_counter()
        for k in range(1, n + 1):
            f.do_steps_until(k * 0.001)
            plant.step(*read())
        apart = (time.perf_counter() - started) / n * 1e6
    return {"system_us_per_step": round(system, 2), "adapter_plus_plant_us_per_step":
            round(apart, 2)}


def run(quick: bool = False) -> dict:
    """The benchmark's figures (see the module's docstring)."""
    sys.path.insert(0, str(ROOT / "bench"))
    costs = step_costs(5_000 if quick else 30_000)
    result = cpu_shares(8.0 if quick else 30.0)
    shares = result["cpu_share"]
    two_nodes = shares["path_filter_node"] + shares["engine_sim_node"]
    return {
        "step_s": 0.001, "output_rate_hz": 100, **costs,
        "cpu_share_fmi_adapter_node_two_fmus": shares["fmi_adapter_node"],
        "cpu_share_path_filter_node": shares["path_filter_node"],
        "cpu_share_engine_sim_node": shares["engine_sim_node"],
        "cpu_share_the_two_nodes": round(two_nodes, 4),
        "ratio_one_node_over_two": round(shares["fmi_adapter_node"] / two_nodes, 3),
        "received_hz": result["received_hz"],
    }
