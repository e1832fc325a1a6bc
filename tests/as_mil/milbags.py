"""Truth data made in MiL, in the shape a DevKit bag has: the commander's
100 Hz samples of a profile (/velDes), the Path Filter's output per command
(/velDesFil), the truth plant under them, and its engine driver's 100 Hz
reports (/engine_data: motor speeds in rpm, reported currents in A). As a
BagData in memory (what devkit_analysis.bagio.read_bag gives) or written
as a ROS 1 bag with rosbags' writer."""
from __future__ import annotations

import math

import numpy as np
from rosbags.rosbag1 import Writer

from as_core.profiles import Profile, Segment, scenario
from as_mil.mil import RecordedCommand, motor_speeds, reported_currents, run_mil
from as_sim import PlantParams
from as_sim.engine_sim import RPM_PER_RAD_S
from devkit_analysis.bagio import COMMAND, ENGINE, FILTERED, BagData, TopicData, typestore

RATE = 100.0
BAG_START = 1000.0  # s: the bag's clock at the plant's start, as a simulated /clock's

# The truth vehicle of the acceptance: each of these moved by 20-40 % from its default.
TRUTH = {"mu_bore": 0.6 * 1.3, "k_stic": 1.0 * 0.7, "K_p": 15.0 * 1.25, "K_i": 30.0 * 0.75,
         "b_w": 0.05 * 1.4, "k_t": 0.022 * 0.8, "J_w": 0.02 * 1.35}


def truth_params(mass: float, **overrides: float) -> PlantParams:
    """The truth vehicle at `mass`."""
    return PlantParams().with_overrides(m=mass, **{**TRUTH, **overrides})


def drive(v: float = 0.3) -> Profile:
    """One straight drive from rest on [0, 4] s, then 2 s at rest: the drive
    alone (the casters trail as they start and never swivel)."""
    return Profile("DRIVE", (Segment(0.0, 4.0, v, 0.0, 1.0, "forward"),), duration=6.0)


def truth_bag(profile_name: str | Profile, mass: float, params: PlantParams | None = None, seed: int = 2,
              filtered: bool = False, name: str | None = None,
              duration: float | None = None) -> BagData:
    """A MiL run of the truth plant as a bag's topics (see the module's doc)."""
    params = params or truth_params(mass)
    profile = scenario(profile_name) if isinstance(profile_name, str) else profile_name
    end = profile.duration + 1.0 if duration is None else duration
    t_cmd = np.arange(0, round(end * RATE)) / RATE
    des = profile.commands(t_cmd)
    sent = des
    if filtered:
        run = run_mil(RecordedCommand("des", t_cmd, des[:, 0], des[:, 1], duration=end),
                      params, "fmu", seed)
        sent = run.cmd[np.round(t_cmd / params.h).astype(int)]
    run = run_mil(RecordedCommand("sent", t_cmd, sent[:, 0], sent[:, 1], duration=end),
                  params, "off", seed)
    t_eng = np.arange(1, round(end * RATE) + 1) / RATE
    k = np.round(t_eng / params.h).astype(int) - 1
    rpm = motor_speeds(run)[k] * params.N_g * RPM_PER_RAD_S
    current = reported_currents(run)[k]
    torque = run.state["T"][k]
    tag = "on" if filtered else "off"
    bag = BagData(name or f"truth_{profile.name}_{mass:g}kg_filter-{tag}.bag")
    bag.topics[COMMAND] = TopicData(COMMAND, t_cmd + BAG_START, {"v": des[:, 0], "w": des[:, 1]})
    if filtered:
        bag.topics[FILTERED] = TopicData(FILTERED, t_cmd + BAG_START,
                                         {"v": sent[:, 0].copy(), "w": sent[:, 1].copy()})
    bag.topics[ENGINE] = TopicData(ENGINE, t_eng + BAG_START, {
        "speed_left": rpm[:, 0], "speed_right": rpm[:, 1], "current_left": current[:, 0],
        "current_right": current[:, 1], "torque_left": torque[:, 0],
        "torque_right": torque[:, 1]})
    return bag


def write_bag(bag: BagData, path: str, drop: dict[str, tuple[float, float]] | None = None,
              until: float | None = None) -> str:
    """`bag`'s topics as a ROS 1 bag at `path`; `drop` maps a topic to a span
    (bag time, s) whose messages are left out, `until` cuts every topic there."""
    ts = typestore()
    T = ts.types

    def header(t: float):
        return _header(T, t)
    V3 = T["geometry_msgs/msg/Vector3"]
    msgs = []
    for topic, data in bag.topics.items():
        for i, t in enumerate(data.t.tolist()):
            if until is not None and t >= until:
                break
            span = (drop or {}).get(topic)
            if span is not None and span[0] <= t < span[1]:
                continue
            if topic == ENGINE:
                f = {k: float(v[i]) for k, v in data.fields.items()}
                msg = T["as_sim/msg/EngineData"](header=header(t), **f)
                kind = "as_sim/msg/EngineData"
            else:
                msg = T["geometry_msgs/msg/TwistStamped"](
                    header=header(t), twist=T["geometry_msgs/msg/Twist"](
                        linear=V3(x=float(data["v"][i]), y=0.0, z=0.0),
                        angular=V3(x=0.0, y=0.0, z=float(data["w"][i]))))
                kind = "geometry_msgs/msg/TwistStamped"
            msgs.append((round(t * 1e9), topic, kind, msg))
    return _write(msgs, path, ts)


MOTORS_MSG = """Header header
float64 left_rad_s
float64 right_rad_s
float64 left_amps
float64 right_amps
"""


def write_foreign_bag(bag: BagData, path: str, gear: float = 20.0) -> str:
    """`bag` as another engine driver records it: the command on /cmd_vel (a
    TwistStamped), the engine data on /motors as its own message type
    my_driver/msg/Motors (wheel speeds in rad/s, currents in A), no torques."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    ts = get_typestore(Stores.ROS1_NOETIC)
    ts.register(get_types_from_msg(MOTORS_MSG, "my_driver/msg/Motors"))
    T = ts.types

    def header(t: float):
        return _header(T, t)
    V3 = T["geometry_msgs/msg/Vector3"]
    to_wheel = 2.0 * math.pi / 60.0 / gear
    msgs = []
    c = bag.topics[COMMAND]
    for i, t in enumerate(c.t.tolist()):
        msgs.append((round(t * 1e9), "/cmd_vel", "geometry_msgs/msg/TwistStamped",
                     T["geometry_msgs/msg/TwistStamped"](header=header(t), twist=T[
                         "geometry_msgs/msg/Twist"](linear=V3(x=float(c["v"][i]), y=0.0, z=0.0),
                                                    angular=V3(x=0.0, y=0.0,
                                                               z=float(c["w"][i]))))))
    e = bag.topics[ENGINE]
    for i, t in enumerate(e.t.tolist()):
        msgs.append((round(t * 1e9), "/motors", "my_driver/msg/Motors", T["my_driver/msg/Motors"](
            header=header(t), left_rad_s=float(e["speed_left"][i]) * to_wheel,
            right_rad_s=float(e["speed_right"][i]) * to_wheel,
            left_amps=float(e["current_left"][i]), right_amps=float(e["current_right"][i]))))
    return _write(msgs, path, ts)


def _header(T, t: float):
    sec = math.floor(t)
    return T["std_msgs/msg/Header"](seq=0, stamp=T["builtin_interfaces/msg/Time"](
        sec=sec, nanosec=min(999_999_999, round((t - sec) * 1e9))), frame_id="base_link")


def _write(msgs: list, path: str, ts) -> str:
    """(ns, topic, type, message) in time order into a bag at `path`."""
    msgs.sort(key=lambda m: m[0])
    with Writer(path) as writer:
        conns = {}
        for ns, topic, kind, msg in msgs:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, kind, typestore=ts)
            writer.write(conns[topic], ns, ts.serialize_ros1(msg, kind))
    return path
