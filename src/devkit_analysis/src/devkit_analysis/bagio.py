"""Reading DevKit bags with rosbags into arrays, one topic at a time.

Works on bags from the real DevKit as well as from the simulator: /velDes,
/velDesFil and the engine data (/engine_data, or /engine-data as the paper
names it) are what is read; the simulator's ground truth (/sim_truth) is
used where present. The package's own message types are registered from
their .msg files, so that a bag without message definitions reads too.
"""
from __future__ import annotations

import os
import pathlib
import struct
from dataclasses import dataclass, field

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

COMMAND, FILTERED, ENGINE, TRUTH = "/velDes", "/velDesFil", "/engine_data", "/sim_truth"
ENGINE_ALIASES = ("/engine_data", "/engine-data")
GAP_FACTOR = 5.0  # a gap is a period this many times the median one


class BagError(Exception):
    """A bag that cannot be read at all; the message names the bag."""


@dataclass
class TopicData:
    """One topic as arrays: `t` in seconds, and one array per field."""

    name: str
    t: np.ndarray
    fields: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(self.t)

    def __getitem__(self, key: str) -> np.ndarray:
        return self.fields[key]


@dataclass
class BagData:
    path: str
    topics: dict[str, TopicData] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        return pathlib.Path(self.path).stem


def _msg_dir() -> pathlib.Path:
    here = pathlib.Path(__file__).resolve()
    candidate = here.parents[3] / "as_sim" / "msg"   # src/devkit_analysis/src/<pkg>/..
    if candidate.is_dir():
        return candidate
    try:
        import rospkg
        return pathlib.Path(rospkg.RosPack().get_path("as_sim")) / "msg"
    except Exception as error:  # pragma: no cover
        raise BagError(f"the as_sim message definitions cannot be found: {error}") from None


_TYPESTORE = None


def typestore():
    """ROS 1 Noetic's types plus as_sim's, from their .msg files."""
    global _TYPESTORE
    if _TYPESTORE is None:
        store = get_typestore(Stores.ROS1_NOETIC)
        types = {}
        for msg in sorted(_msg_dir().glob("*.msg")):
            types.update(get_types_from_msg(msg.read_text(), f"as_sim/msg/{msg.stem}"))
        store.register(types)
        _TYPESTORE = store
    return _TYPESTORE


def _fields(msgtype: str, msg) -> tuple:
    if msgtype == "geometry_msgs/msg/TwistStamped":
        return msg.twist.linear.x, msg.twist.angular.z
    if msgtype == "as_sim/msg/EngineData":
        return (msg.speed_left, msg.speed_right, msg.current_left, msg.current_right,
                msg.torque_left, msg.torque_right)
    if msgtype == "as_sim/msg/CasterTruth":
        return (msg.pose.x, msg.pose.y, msg.pose.theta, msg.v, msg.w, *msg.caster_angle,
                *msg.caster_mode, *msg.bore_torque)
    raise BagError(f"unexpected message type {msgtype}")


# Direct decoders of the ROS 1 wire format for the types we know, used where a
# connection's md5 says the definition is ours: several times faster than a
# general deserialisation. Anything else is deserialised by its own definition.
_HEADER = struct.Struct("<IIII")  # seq, stamp.sec, stamp.nsec, len(frame_id)
_FAST = {
    "geometry_msgs/msg/TwistStamped": (struct.Struct("<6d"), lambda v: (v[0], v[5])),
    "as_sim/msg/EngineData": (struct.Struct("<6d"), lambda v: v),
    "as_sim/msg/CasterTruth": (struct.Struct("<3d3d4d4b4d6d"),
                               lambda v: (v[0], v[1], v[2], v[3], v[5], *v[6:18])),
}


def _fast_decoder(msgtype: str, digest: str):
    """A function raw -> (stamp seconds, fields...), or None to deserialise."""
    if msgtype not in _FAST or typestore().generate_msgdef(msgtype)[1] != digest:
        return None
    body, pick = _FAST[msgtype]
    header, unpack = _HEADER.unpack_from, body.unpack_from

    def decode(raw):
        _, sec, nsec, n = header(raw, 0)
        return (sec + nsec * 1e-9, *pick(unpack(raw, 16 + n)))
    return decode


FIELD_NAMES = {
    "geometry_msgs/msg/TwistStamped": ("v", "w"),
    "as_sim/msg/EngineData": ("speed_left", "speed_right", "current_left", "current_right",
                              "torque_left", "torque_right"),
    "as_sim/msg/CasterTruth": ("x", "y", "theta", "v", "w", "phi_LF", "phi_RF", "phi_LB",
                               "phi_RB", "mode_LF", "mode_RF", "mode_LB", "mode_RB",
                               "bore_LF", "bore_RF", "bore_LB", "bore_RB"),
}


def _check_times(bag: BagData, topic: str, t: np.ndarray, values: np.ndarray):
    """Sort out-of-order stamps and report them and any gaps, naming bag and topic."""
    if len(t) > 1 and np.any(np.diff(t) < 0):
        n = int(np.sum(np.diff(t) < 0))
        bag.problems.append(f"{bag.path}: {topic}: {n} stamps out of order; sorted")
        order = np.argsort(t, kind="stable")
        t, values = t[order], values[order]
    if len(t) > 10:
        dt = np.diff(t)
        median = float(np.median(dt))
        gaps = np.flatnonzero(dt > GAP_FACTOR * max(median, 1e-6))
        if gaps.size:
            worst = gaps[np.argmax(dt[gaps])]
            bag.problems.append(
                f"{bag.path}: {topic}: {gaps.size} gaps longer than {GAP_FACTOR:g} times the "
                f"median period {median * 1e3:.1f} ms, the longest {dt[worst]:.3f} s at "
                f"t = {t[worst]:.3f} s")
    return t, values


def read_bag(path: str, time_source: str = "header", progress=None) -> BagData:
    """Read the DevKit topics of one bag.

    Args:
        path: the .bag file.
        time_source: "header" (header stamps where set, else record time) or "record".
        progress: called with the fraction read, now and then.

    Raises:
        BagError: the bag cannot be opened at all (missing, not a bag, no index).
    """
    if time_source not in ("header", "record"):
        raise BagError(f"time source {time_source!r}: use 'header' or 'record'")
    bag = BagData(os.fspath(path))
    if not os.path.exists(bag.path):
        raise BagError(f"{bag.path}: no such bag")
    wanted = {COMMAND, FILTERED, TRUTH, *ENGINE_ALIASES}
    try:
        reader = AnyReader([pathlib.Path(bag.path)], default_typestore=typestore())
        reader.open()
    except Exception as error:
        raise BagError(f"{bag.path}: cannot be read ({error}); if it is a truncated "
                       f"recording, 'rosbag reindex' repairs it") from None
    try:
        conns = [c for c in reader.connections if c.topic in wanted]
        rows: dict[str, list] = {c.topic: [] for c in conns}
        types = {c.topic: c.msgtype for c in conns}
        total = sum(c.msgcount for c in conns) or 1
        done = 0
        decoders = {c.id: _fast_decoder(c.msgtype, c.digest) for c in conns}
        try:
            for conn, timestamp, raw in reader.messages(connections=conns):
                decode = decoders[conn.id]
                if decode is not None:
                    row = decode(raw)
                else:
                    msg = reader.deserialize(raw, conn.msgtype)
                    stamp = msg.header.stamp
                    row = (stamp.sec + stamp.nanosec * 1e-9, *_fields(conn.msgtype, msg))
                if time_source == "record" or row[0] == 0.0:
                    row = (timestamp * 1e-9, *row[1:])
                rows[conn.topic].append(row)
                done += 1
                if progress is not None and done % 20000 == 0:
                    progress(done / total)
        except Exception as error:
            counts = ", ".join(f"{k} {len(v)}" for k, v in rows.items())
            bag.problems.append(f"{bag.path}: reading stopped early ({error}); kept what was "
                                f"read: {counts} messages")
    finally:
        reader.close()
    for topic, data in rows.items():
        if not data:
            continue
        arr = np.array(data, dtype=float)
        t, values = _check_times(bag, topic, arr[:, 0], arr[:, 1:])
        name = ENGINE if topic in ENGINE_ALIASES else topic
        bag.topics[name] = TopicData(name, t, dict(zip(FIELD_NAMES[types[topic]], values.T)))
    for topic, label in ((COMMAND, "the commands"), (ENGINE, "the engine data")):
        if topic not in bag.topics:
            bag.problems.append(f"{bag.path}: no {topic}" +
                                (" (nor /engine-data)" if topic == ENGINE else "") +
                                f": without {label} this bag cannot be analysed")
    if FILTERED not in bag.topics:
        bag.notes.append(f"{bag.path}: no {FILTERED}: taken as a run without the Path Filter")
    return bag
