"""Bags written by the tests themselves with rosbags' writer, from arrays."""
from __future__ import annotations

import math

import numpy as np
from rosbags.rosbag1 import Writer

from devkit_analysis.bagio import typestore

TS = typestore()
T = TS.types


def header(t: float, frame: str = "base_link"):
    sec = math.floor(t)
    return T["std_msgs/msg/Header"](seq=0, stamp=T["builtin_interfaces/msg/Time"](
        sec=sec, nanosec=round((t - sec) * 1e9)), frame_id=frame)


def twist(t, v, w):
    V3 = T["geometry_msgs/msg/Vector3"]
    return T["geometry_msgs/msg/TwistStamped"](header=header(t), twist=T["geometry_msgs/msg/Twist"](
        linear=V3(x=v, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=w)))


def engine(t, speeds, currents, torques):
    return T["as_sim/msg/EngineData"](header=header(t), speed_left=speeds[0],
                                      speed_right=speeds[1], current_left=currents[0],
                                      current_right=currents[1], torque_left=torques[0],
                                      torque_right=torques[1])


def command(t: float) -> tuple[float, float]:
    """forward 0.3 m/s on [1, 3), CW turn on the spot -0.5 rad/s on [4, 6)."""
    if 1.0 <= t < 3.0:
        return 0.3, 0.0
    if 4.0 <= t < 6.0:
        return 0.0, -0.5
    return 0.0, 0.0


def rpm(v, w, gear=20.0, r_w=0.1, gauge=0.4):
    to_rpm = gear * 60.0 / (2.0 * math.pi)
    return (v - w * gauge / 2) / r_w * to_rpm, (v + w * gauge / 2) / r_w * to_rpm


def currents(t, scale=1.0):
    """A known trace: 2 A driving forward; in the turn a peak of +15 A left at 4.2 s
    and -15 A right at 4.3 s on a 5 A base; torques at the 8 N m limit for 0.1 s."""
    il = ir = 0.0
    if 1.0 <= t < 3.0:
        il = ir = 2.0
    if 4.0 <= t < 6.0:
        il, ir = 5.0, -5.0
        if abs(t - 4.2) < 1e-6:
            il = 15.0
        if abs(t - 4.3) < 1e-6:
            ir = -15.0
    il, ir = il * scale, ir * scale
    tl, tr = il * 0.44, ir * 0.44
    if 4.1 <= t < 4.2 - 1e-9:
        tl = 8.0
    return (il, ir), (tl, tr)


HOLD = 0.5  # s the simulated engine driver holds its last command (cmd_timeout)


def write_bag(path, *, scale=1.0, duration=7.0, filtered=True, engine_topic="/engine_data",
              drop_engine=None, shuffle_commands=False, stamp_offset=0.0, delay=0.2,
              filter_dies=None, begin=0.0, drop=None, corrupt=None, clock_back=None):
    """A 100 Hz DevKit bag: /velDes, /velDesFil (a copy), engine data whose
    wheel speeds follow the command `delay` s late. `duration` < 7 s cuts it
    (as a Ctrl-C of the recording does); `filter_dies` at that time the Path
    Filter stops publishing, and HOLD s later the drives stop (zero speeds and
    currents), as the engine driver does when its command is older than that.
    `begin` > 0 starts the recording late; `drop` maps a topic to a (from, to)
    span in which its messages are left out, `corrupt` one in which /velDes
    carries NaN commands or the engine data NaN currents. `clock_back` =
    (at, by): from `at` s on, the header stamps are `by` s earlier (a
    simulator started again while rosbag recorded)."""
    spans = dict(drop or {})
    if drop_engine:
        spans[engine_topic] = drop_engine

    def dropped(topic, t, spans=spans):
        return topic in spans and spans[topic][0] <= t < spans[topic][1]

    def corrupted(topic, t):
        return dropped(topic, t, dict(corrupt or {}))

    with Writer(path) as writer:
        c_cmd = writer.add_connection("/velDes", "geometry_msgs/msg/TwistStamped", typestore=TS)
        c_fil = writer.add_connection("/velDesFil", "geometry_msgs/msg/TwistStamped",
                                      typestore=TS) if filtered else None
        c_eng = writer.add_connection(engine_topic, "as_sim/msg/EngineData", typestore=TS)
        times = np.arange(round(begin * 100), round(duration * 100)) / 100.0
        order = list(range(len(times)))
        clock = [t + stamp_offset - (clock_back[1] if clock_back and t >= clock_back[0] else 0.0)
                 for t in times]
        stamps = list(clock)
        if shuffle_commands:
            stamps[100], stamps[101] = stamps[101], stamps[100]
        for k in order:
            t = float(times[k])
            ns = round(t * 1e9)
            v, w = command(t) if not corrupted("/velDes", t) else (math.nan, 0.0)
            data = TS.serialize_ros1(twist(stamps[k], v, w), "geometry_msgs/msg/TwistStamped")
            if not dropped("/velDes", t):
                writer.write(c_cmd, ns, data)
            if c_fil is not None and (filter_dies is None or t < filter_dies) and \
                    not dropped("/velDesFil", t):
                writer.write(c_fil, ns, data)
            if dropped(engine_topic, t):
                continue
            i, tq = currents(t, scale)
            if corrupted(engine_topic, t):
                i = (math.nan, i[1])
            speeds = rpm(*command(t - delay))
            if filter_dies is not None and t >= filter_dies + HOLD:
                i, tq, speeds = (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)
            writer.write(c_eng, ns, TS.serialize_ros1(engine(clock[k], speeds, i, tq),
                                                      "as_sim/msg/EngineData"))
