"""What a DevKit launch in lockstep must record, computed without ROS, and
the bags' contents to compare with it.

* :func:`messages`: a bag's messages by topic, each as its bytes with the
  header's sequence number zeroed (rosbag keeps what the publisher sent).
* :func:`mil_reports`: as_mil.mil's launch schedule, sampled as the engine
  driver reports (every 10 ms, stamped with ROS time = 1 s + plant time).
* :func:`system_messages`: the ``plant:=fmu`` node's FMU system, driven
  by the launch schedule's commands tick by tick through fmi_adapter's own
  SystemRunner, with the parameters the launch gives the node
  (``roslaunch --dump-params``): what its topics must carry.
"""
from __future__ import annotations

import io
import subprocess

import numpy as np
import yaml

from conftest import ROOT

CLOCK_START_NS = 1_000_000_000  # the clock masters' start (as_sim.engine_sim_node, LockstepClock)
TICK_NS = 10_000_000            # the launch's clock_period
RECORDED = ("/velDes", "/velDesFil", "/engine_data", "/measured_velocity", "/sim_truth")


def messages(path: str) -> dict[str, list[bytes]]:
    """Every message of `path` by topic, serialised with header.seq = 0."""
    import rosbag
    out: dict[str, list[bytes]] = {}
    with rosbag.Bag(path) as bag:
        for topic, msg, _ in bag.read_messages():
            out.setdefault(topic, []).append(_bytes(msg))
    return out


def _bytes(msg) -> bytes:
    msg.header.seq = 0
    buf = io.BytesIO()
    msg.serialize(buf)
    return buf.getvalue()


def launch_params(*args: str) -> dict:
    """The parameters devkit.launch sets with `args` (name:=value)."""
    out = subprocess.run(["roslaunch", "--dump-params", str(ROOT / "launch/devkit.launch"),
                          "bag_dir:=/tmp", *args], capture_output=True, text=True, timeout=60,
                         check=True).stdout
    return yaml.safe_load(out)


def filter_params(path_filter: str) -> dict | None:
    """The Path Filter parameters the launch loads for path_filter:=`path_filter`."""
    if path_filter == "false":
        return None
    params = launch_params(f"path_filter:={path_filter}")
    names = ("x_c", "y_c", "r_c", "trail_c", "w_max", "T_phi", "T_w", "phi_hat_init",
             "w_hat_init", "h_int", "v_eps")
    return {name: params[f"/PathFilter/{name}"] for name in names
            if f"/PathFilter/{name}" in params}


def mil_reports(profile: str, path_filter: str, mass: float, seed: int = 1) -> dict:
    """The engine driver's reports of as_mil.mil's launch schedule: stamps
    (ns), currents (A) and speeds (rpm) of each, as the bag's /engine_data
    has them."""
    from as_core.profiles import scenario
    from as_mil.mil import run_mil
    from as_sim.engine_sim import RPM_PER_RAD_S
    from as_sim.params import PlantParams
    params = PlantParams().with_overrides(m=mass)
    kind = {"false": "off", "true": "fmu", "feedback": "feedback"}[path_filter]
    run = run_mil(scenario(profile), params, filter=kind, seed=seed, schedule="launch",
                  filter_params=filter_params(path_filter))
    every = round(TICK_NS / (params.h * 1e9))
    at = np.arange(every - 1, len(run.t), every)  # the step that ends at each report
    assert run.reported is not None
    return {"stamp": CLOCK_START_NS + (at + 1) * round(params.h * 1e9),
            "current": run.reported[at],
            "speed": run.state["Omega"][at] * params.N_g * RPM_PER_RAD_S}


def bag_reports(path: str) -> dict:
    """The bag's /engine_data as :func:`mil_reports` gives it."""
    import rosbag
    rows = []
    with rosbag.Bag(path) as bag:
        for _, m, _ in bag.read_messages(topics=["/engine_data"]):
            rows.append((m.header.stamp.to_nsec(), m.current_left, m.current_right,
                         m.speed_left, m.speed_right))
    data = np.array(rows)
    return {"stamp": data[:, 0].astype(np.int64), "current": data[:, 1:3],
            "speed": data[:, 3:5]}


def system_messages(profile: str, *args: str) -> dict[str, list[bytes]]:
    """What the plant:=fmu node publishes on its mapped topics in lockstep,
    computed by its SystemRunner without ROS: its outputs at the start, then
    at each tick the commander's sample (as /velDes brings it, at the tick)
    and a step to the next tick, until the tick of the last sample."""
    import rospy
    from geometry_msgs.msg import TwistStamped

    from as_core.profiles import scenario
    from as_mil.mil import LaunchSchedule
    from fmi_adapter.messages import read_inputs, read_outputs
    from fmi_adapter.system import FMISystem
    from fmi_adapter.system_description import read_system
    from fmi_adapter.system_runner import SystemRunner
    dumped = launch_params("plant:=fmu", f"profile:={profile}", *args)
    node = "/devkit_fmus/"
    p: dict = {}  # --dump-params flattens the node's namespace: nest it again
    for key, value in dumped.items():
        if key.startswith(node):
            *path, leaf = key[len(node):].split("/")
            level = p
            for part in path:
                level = level.setdefault(part, {})
            level[leaf] = value
    system = FMISystem(read_system(p["system"], node + "system"), p["interpolate_input"],
                       instance_prefix=node)
    inputs = read_inputs(p["inputs"], system, node + "inputs")
    outputs = read_outputs(p["outputs"], system, node + "outputs")
    runner = SystemRunner(system, inputs, outputs, budget=10.0)
    topics = {out.mapping.key: rospy.resolve_name(out.mapping.topic, "/")
              for out in runner.outputs}
    out: dict[str, list[bytes]] = {}

    def publish(key, msg) -> None:
        out.setdefault(topics[key], []).append(_bytes(msg))

    schedule = LaunchSchedule()
    samples = schedule.samples(scenario(profile))
    lead = round(schedule.start_delay * 1e9 / TICK_NS)
    try:
        runner.start(CLOCK_START_NS, None)
        runner.publish_all(publish)
        for k in range(lead + len(samples)):
            t = CLOCK_START_NS + k * TICK_NS
            if k >= lead:
                v, w = samples[k - lead]
                msg = TwistStamped()
                msg.header.stamp = rospy.Time(nsecs=t)
                msg.header.frame_id = "base_link"
                msg.twist.linear.x, msg.twist.angular.z = v, w
                out.setdefault("/velDes", []).append(_bytes(msg))
                runner.on_input(0, msg, t)
            if k < lead + len(samples) - 1:
                runner.advance(t + TICK_NS, publish, keep_going=lambda: True)
    finally:
        runner.close()
    return out
