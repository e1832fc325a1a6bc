"""Reading DevKit bags with rosbags into arrays, one topic at a time.

Works on bags from the real DevKit as well as from the simulator: /velDes,
/velDesFil and the engine data (/engine_data, or /engine-data as the paper
names it) are what is read; the simulator's ground truth (/sim_truth) is
used where present. The package's own message types are registered from
their .msg files, so that a bag without message definitions reads too.

A bag holds one run, or what comes after the first is left out, named
(:func:`second_run`): a topic with a second publisher (the connection
headers' callerid: a node left running beside the launch's, two players), a
publisher's header seq that stops counting up (the node started again, two
bags played at once into one recording), a clock set back (the header stamps,
whatever the time base). Never are two runs analysed as one.

A file that is no readable bag gets a message saying what it is instead (a
folder, an empty file, not a bag, a bag cut within its header); only a real
ROS 1 bag without its index (a recording killed with kill -9, a cut copy) gets
the hint to run `rosbag reindex`. A `.bag.active` file, once reindexed, reads
as any bag.
"""
from __future__ import annotations

import math
import os
import pathlib
import re
import struct
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from rosbags.rosbag1 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from node_kit.ros_time import CLOCK_RESET_NS

from .errors import BagError

COMMAND, FILTERED, ENGINE, TRUTH = "/velDes", "/velDesFil", "/engine_data", "/sim_truth"
ENGINE_ALIASES = ("/engine_data", "/engine-data")
TOPICS = (COMMAND, FILTERED, ENGINE, TRUTH)  # the topics read_bag gives (the engine's by this name)
GAP_FACTOR = 5.0  # a gap is a period this many times the median one
MAGIC = b"#ROSBAG V2.0\n"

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
    """The DevKit topics of one bag.

    `problems` are what keeps (part of) the bag from being analysed (a needed
    topic absent, reading stopped early); `notes` are facts worth a line that
    leave the numbers standing (short gaps, stamps sorted, how the filter was
    told).
    """

    path: str
    topics: dict[str, TopicData] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        """The bag's file name without .bag (or .bag.active), as text: bytes
        of a name that are not UTF-8 become U+FFFD (the tables, the topic CSVs'
        names and the terminal take it as it is)."""
        name = pathlib.Path(self.path).name
        for suffix in (".active", ".bag"):
            name = name.removesuffix(suffix)
        return os.fsencode(name).decode("utf-8", errors="replace")


def _msg_dir() -> pathlib.Path:
    here = pathlib.Path(__file__).resolve()
    candidate = here.parents[3] / "as_sim" / "msg"   # src/devkit_analysis/src/<pkg>/..
    if candidate.is_dir():
        return candidate
    try:
        import rospkg
        return pathlib.Path(rospkg.RosPack().get_path("as_sim")) / "msg"
    except Exception as error:  # noqa: BLE001  # pragma: no cover  (rospkg's many kinds)
        raise BagError(f"the as_sim message definitions cannot be found: {error}") from None


_TYPESTORE: Typestore | None = None


def typestore() -> Typestore:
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


def _fields(msgtype: str, msg: Any) -> tuple:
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


def _fast_decoder(msgtype: str, digest: str) -> Callable[[bytes], tuple] | None:
    """A function raw -> (header seq, stamp seconds, fields...), or None to deserialise."""
    if msgtype not in _FAST or typestore().generate_msgdef(msgtype)[1] != digest:
        return None
    body, pick = _FAST[msgtype]
    header, unpack = _HEADER.unpack_from, body.unpack_from

    def decode(raw: bytes) -> tuple:
        seq, sec, nsec, n = header(raw, 0)
        return (seq, sec + nsec * 1e-9, *pick(unpack(raw, 16 + n)))
    return decode


FIELD_NAMES = {
    "geometry_msgs/msg/TwistStamped": ("v", "w"),
    "as_sim/msg/EngineData": ("speed_left", "speed_right", "current_left", "current_right",
                              "torque_left", "torque_right"),
    "as_sim/msg/CasterTruth": ("x", "y", "theta", "v", "w", "phi_LF", "phi_RF", "phi_LB",
                               "phi_RB", "mode_LF", "mode_RF", "mode_LB", "mode_RB",
                               "bore_LF", "bore_RF", "bore_LB", "bore_RB"),
}


@dataclass
class Stream:
    """One topic's messages in the order read (record time), as the one-run
    check (:func:`second_run`) needs them."""

    record: np.ndarray          # record time, s
    stamp: np.ndarray           # header stamp, s (0 where unset)
    seq: np.ndarray             # header seq
    caller: list[str]           # each message's publisher (its connection's callerid)


def second_run(stream: Stream) -> tuple[int, str] | None:
    """Where in `stream` a second run begins, and the evidence in words;
    None when the topic holds one run.

    Evidence, the earliest counting: (1) a second publisher (callerid) on the
    topic, at its first message: at once with the first (two sources of one
    topic, as a node left running beside the launch's), or after it (a
    second run); (2) a header seq that does not count up, as one publisher's
    does (rospy's count 1, 2, 3 ...): the publisher started again, or two
    streams interleave (two bags played at once); a seq that never changes
    (roscpp leaves it 0) says nothing; (3) a header stamp a second or more
    before the one before it (CLOCK_RESET_NS): a clock set back, a simulator
    started again. A smaller step back is a race between publishers, sorted
    later (_check_times).
    """
    found: list[tuple[int, str]] = []
    callers = stream.caller
    first = callers[0] if callers else ""
    other = next((k for k, c in enumerate(callers) if c != first), None)
    if other is not None:
        second = callers[other]
        names = sorted(set(callers))
        still = any(c == first for c in callers[other:])
        how = ("at once: two sources of one topic, not one run" if still else
               "one after the other: a second run")
        found.append((other, f"{len(names)} publishers in the bag's connection headers, "
                             f"{', '.join(names)}: {second} from t = {stream.record[other]:.3f} "
                             f"s (record time) beside {first}, {how}"))
    seq = stream.seq
    if len(seq) > 1 and np.any(seq != seq[0]):
        down = np.flatnonzero(np.diff(seq) <= 0)
        if down.size:
            k = int(down[0]) + 1
            found.append((k, f"its header seq does not count up: {int(seq[k])} follows "
                             f"{int(seq[k - 1])} at t = {stream.record[k]:.3f} s (record time): "
                             f"its publisher started again, or a second stream of it interleaves "
                             f"({down.size} such steps)"))
    stamps = stream.stamp
    back = np.flatnonzero(np.diff(stamps) <= -CLOCK_RESET_NS * 1e-9)
    if back.size:
        k = int(back[0]) + 1
        found.append((k, f"the clock was set back from t = {stamps[k - 1]:.3f} s to "
                         f"{stamps[k]:.3f} s"))
    return min(found, key=lambda f: f[0]) if found else None


def _one_run(bag: BagData, streams: dict[str, Stream]) -> dict[str, np.ndarray]:
    """Which messages of each topic belong to the bag's first run: all, or
    those recorded before the earliest evidence of a second one (any topic's,
    :func:`second_run`); a problem line names the evidence and what is left
    out, so that no segment is analysed across two runs."""
    evidence = {topic: found for topic, s in streams.items() if (found := second_run(s))}
    keep = {topic: np.ones(len(s.record), dtype=bool) for topic, s in streams.items()}
    if not evidence:
        return keep
    cut = min(streams[topic].record[k] for topic, (k, _) in evidence.items())
    said, with_it = [], []
    for topic, s in streams.items():
        keep[topic] = s.record < cut
        left = int(len(s.record) - keep[topic].sum())
        if topic in evidence and s.record[evidence[topic][0]] == cut:
            why = ("a run cannot be analysed across a clock reset" if "set back" in
                   evidence[topic][1] else "a bag of more than one run is not analysed as one")
            said.append(f"{bag.path}: {topic}: {evidence[topic][1]}; the {left} messages from "
                        f"there on are left out ({why})")
        elif left:
            with_it.append(f"{bag.path}: {topic}: the {left} messages recorded from "
                           f"t = {cut:.3f} s (record time) on are left out with it")
    bag.problems.extend(said + with_it)  # the evidence first, then what goes with it
    return keep


def _check_times(bag: BagData, topic: str, t: np.ndarray,
                 values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sort out-of-order stamps and note them and any gaps, naming bag and topic.

    A gap is noted here only; whether it costs a segment its numbers is the
    analysis' call (analysis.silent_spans), against the segment's window.
    A clock set back (a step back of a second or more) never gets here: it
    begins a second run, left out before (_one_run).
    """
    if len(t) > 1 and np.any(np.diff(t) < 0):
        n = int(np.sum(np.diff(t) < 0))
        bag.notes.append(f"{bag.path}: {topic}: {n} stamps out of order; sorted")
        order = np.argsort(t, kind="stable")
        t, values = t[order], values[order]
    if len(t) > 10:
        dt = np.diff(t)
        median = float(np.median(dt))
        gaps = np.flatnonzero(dt > GAP_FACTOR * max(median, 1e-6))
        if gaps.size:
            worst = gaps[np.argmax(dt[gaps])]
            bag.notes.append(
                f"{bag.path}: {topic}: {gaps.size} gaps longer than {GAP_FACTOR:g} times the "
                f"median period {median * 1e3:.1f} ms, the longest {dt[worst]:.3f} s at "
                f"t = {t[worst]:.3f} s")
    return t, values


def _record_fields(head: bytes, pos: int) -> tuple[dict[str, bytes], int] | None:
    """The header fields of the bag record at `pos` and the offset after the
    record, or None when `head` ends inside it (ROS bag format 2.0: a u32
    header length, fields of u32 length + b"name=value", a u32 data length)."""
    if pos + 4 > len(head):
        return None
    (length,) = struct.unpack_from("<I", head, pos)
    end = pos + 4 + length
    if end + 4 > len(head):
        return None
    fields, k = {}, pos + 4
    while k + 4 <= end:
        (n,) = struct.unpack_from("<I", head, k)
        name, _, value = head[k + 4:k + 4 + n].partition(b"=")
        fields[name.decode("latin-1")] = value
        k += 4 + n
    (data_length,) = struct.unpack_from("<I", head, end)
    return fields, end + 4 + data_length


def _reindex_hint(path: str) -> str:
    return f"'rosbag reindex {path}' rebuilds the index from its complete chunks"


def _reindexed_copy(path: str) -> str | None:
    """The bag that `rosbag reindex` made from `path` when `path` is the backup
    it keeps (x.orig.bag of x.bag, x.bag.orig.active of x.bag.active)."""
    for backup, original in ((".orig.bag", ".bag"), (".bag.orig.active", ".bag.active")):
        if path.endswith(backup):
            candidate = path[:-len(backup)] + original
            if os.path.isfile(candidate):
                return candidate
    return None


def check_bag_file(path: str) -> None:
    """Refuse, with what it is instead, a file that cannot be read as a bag.

    Args:
        path: the file given as a bag.

    Raises:
        BagError: a missing path, a folder (a ROS 2 bag among them), an empty
            file, a file that is no ROS 1 bag, a bag cut within its header (no
            message in it), or an unindexed bag (a recording that did not end
            cleanly, a cut copy; the only case with the `rosbag reindex` hint).
    """
    p = pathlib.Path(path)
    if not p.exists():
        raise BagError(f"{path}: no such file")
    if p.is_dir():
        if (p / "metadata.yaml").exists():
            raise BagError(f"{path}: is a ROS 2 bag (a folder with metadata.yaml); only ROS 1 "
                           f"bags are read")
        raise BagError(f"{path}: is a folder, not a bag; for the bags in it give {path}/*.bag")
    size = p.stat().st_size
    if size == 0:
        raise BagError(f"{path}: is empty (0 bytes): nothing was recorded into it")
    try:
        with open(p, "rb") as f:
            head = f.read(8192)
    except OSError as error:
        raise BagError(f"{path}: cannot be opened: {error.strerror}") from None
    if not head.startswith(MAGIC):
        if MAGIC.startswith(head):
            raise BagError(f"{path}: is a bag cut short within its first line ({size} bytes): "
                           f"it holds no message")
        version = re.match(rb"#ROSBAG V(\d+)\.(\d+)\n", head)
        if version:
            raise BagError(f"{path}: is a bag of format version {version[1].decode()}."
                           f"{version[2].decode()}; only version 2.0 (ROS 1) is read")
        raise BagError(f"{path}: is not a ROS 1 bag (it does not begin with '#ROSBAG V2.0')")
    record = _record_fields(head, len(MAGIC))
    if record is None or record[1] > size or "index_pos" not in record[0]:
        raise BagError(f"{path}: is a bag cut short within its header ({size} bytes): it "
                       f"holds no message")
    index_pos = int.from_bytes(record[0]["index_pos"][:8], "little")
    counts = [int.from_bytes(record[0].get(k, b"")[:4], "little")
              for k in ("conn_count", "chunk_count")]
    # an index at the very end of the file is an empty one (a bag reindexed
    # from a recording that kept no whole chunk); beyond the end, a cut
    cut = index_pos > size or (index_pos == size and any(counts))
    if index_pos == 0 or cut:
        reindexed = _reindexed_copy(path)
        if reindexed:
            raise BagError(f"{path}: is the unindexed original that rosbag reindex keeps; read "
                           f"the reindexed {reindexed}")
    if index_pos == 0:
        active = " (if rosbag record is still writing it, wait until it ends)" \
            if path.endswith(".active") else ""
        raise BagError(f"{path}: is a bag without its index{active}: its recording did not "
                       f"end cleanly (rosbag record killed, the machine stopped, or a cut copy); "
                       + _reindex_hint(path))
    if cut:
        raise BagError(f"{path}: is a bag cut short at {size} bytes: its index, which began at "
                       f"byte {index_pos}, is missing; " + _reindex_hint(path))


def _bag_typestore(reader: Reader) -> Typestore:
    """Our types, overridden by the definitions the bag itself carries (a real
    DevKit's EngineData may differ from ours); used where the direct decoders
    do not apply."""
    types: dict[str, Any] = dict(typestore().fielddefs)
    for conn in reader.connections:
        if conn.msgdef.data:
            types.update(get_types_from_msg(conn.msgdef.data, conn.msgtype))
    store = get_typestore(Stores.EMPTY)
    store.register(types)
    return store


class MappingError(BagError):
    """A mapped field that the bag's messages do not have."""


@dataclass(frozen=True)
class BagMapping:
    """Where a bag that is not ours keeps what the DevKit's bags keep, as the
    FMU system's message mapping says it for a node: the bag's topic of each
    of ours, and, for a message type of its own, the field (a dotted path in
    the message) of each of ours.

    Args:
        topics: our topic (COMMAND, FILTERED, ENGINE) -> the bag's.
        fields: our topic -> {our field (FIELD_NAMES) -> the bag's field path}.

    Raises:
        BagError: a topic that is not one of ours, a field that is not one of
            the topic's, a topic given twice.
    """

    topics: Mapping[str, str] = field(default_factory=dict)
    fields: Mapping[str, Mapping[str, str]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        ours = (COMMAND, FILTERED, ENGINE)
        for topic in (*self.topics, *self.fields):
            if topic not in ours:
                raise BagError(f"topic mapping: {topic} is not one of {', '.join(ours)}")
        theirs = list(self.topics.values())
        if len(set(theirs)) != len(theirs):
            raise BagError(f"topic mapping: a bag topic is given for two of ours: {theirs}")
        for topic, paths in self.fields.items():
            known = FIELD_NAMES["as_sim/msg/EngineData" if topic == ENGINE
                                else "geometry_msgs/msg/TwistStamped"]
            for name in paths:
                if name not in known:
                    raise BagError(f"field mapping of {topic}: {name} is not one of its "
                                   f"fields ({', '.join(known)})")

    def ours(self, bag_topic: str) -> str | None:
        """Our topic that the bag's `bag_topic` holds, or None."""
        for mine, theirs in self.topics.items():
            if theirs == bag_topic:
                return mine
        if bag_topic in self.topics:  # ours under another name: its own is not it
            return None
        if bag_topic in ENGINE_ALIASES:
            return ENGINE
        return bag_topic if bag_topic in TOPICS else None


def _mapped_fields(msg: Any, paths: Mapping[str, str], names: tuple[str, ...],
                   topic: str) -> tuple:
    """The values of our fields `names` from a message of the bag's own type."""
    out = []
    for name in names:
        path = paths.get(name)
        if path is None:
            out.append(math.nan)
            continue
        value = msg
        for part in path.split("."):
            if not hasattr(value, part):
                raise MappingError(f"{topic}: its messages have no field {path} (mapped to "
                                   f"{name})")
            value = getattr(value, part)
        out.append(float(value))
    return tuple(out)


def _stamp(msg: Any) -> float:
    header = getattr(msg, "header", None)
    if header is None:
        return 0.0  # no header: the record time (read_bag's rule for unset stamps)
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def read_bag(path: str, time_source: str = "header",
             progress: Callable[[float], None] | None = None,
             mapping: BagMapping | None = None) -> BagData:
    """Read the DevKit topics of one bag.

    Args:
        path: the .bag file (or a reindexed .bag.active).
        time_source: "header" (header stamps where set, else record time) or "record".
        progress: called with the fraction read, now and then.
        mapping: where a bag that is not ours keeps our topics and fields.

    Raises:
        BagError: the bag cannot be opened at all (see check_bag_file; a damaged
            index gets the reindex hint too), or an unknown time source.
    """
    if time_source not in ("header", "record"):
        raise BagError(f"time source {time_source!r}: use 'header' or 'record'")
    bag = BagData(os.fspath(path))
    check_bag_file(bag.path)
    mapping = mapping or BagMapping()
    reader = Reader(pathlib.Path(bag.path))
    try:
        reader.open()
        store = _bag_typestore(reader)
    # a damaged index or message definition surfaces as any of rosbags',
    # struct's or the decompressors' errors: each means this bag cannot be read
    except Exception as error:  # noqa: BLE001
        raise BagError(f"{bag.path}: its index cannot be read ({error}); "
                       + _reindex_hint(bag.path)) from None
    try:
        conns = [c for c in reader.connections if mapping.ours(c.topic) is not None]
        rows: dict[str, list] = {c.topic: [] for c in conns}
        callers: dict[str, list[str]] = {c.topic: [] for c in conns}
        types = {c.topic: c.msgtype for c in conns}
        # the publisher of each connection, as its header names it (rosbags: ext.callerid)
        caller_of = {c.id: getattr(getattr(c, "ext", None), "callerid", None) or "?"
                     for c in conns}
        paths = {c.topic: mapping.fields.get(mapping.ours(c.topic) or "") for c in conns}
        for c in conns:
            if paths[c.topic] is not None:  # our field names, whatever the bag's type
                types[c.topic] = ("as_sim/msg/EngineData" if mapping.ours(c.topic) == ENGINE
                                  else "geometry_msgs/msg/TwistStamped")
        total = sum(c.msgcount for c in conns) or 1
        done = 0
        decoders = {c.id: None if paths[c.topic] is not None
                    else _fast_decoder(c.msgtype, c.digest) for c in conns}
        try:
            for conn, timestamp, raw in reader.messages(connections=conns):
                decode = decoders[conn.id]
                mapped = paths[conn.topic]
                if decode is not None:
                    row = decode(raw)
                else:
                    msg: Any = store.deserialize_ros1(raw, conn.msgtype)
                    got = (_fields(conn.msgtype, msg) if mapped is None else
                           _mapped_fields(msg, mapped, FIELD_NAMES[types[conn.topic]],
                                          conn.topic))
                    header = getattr(msg, "header", None)
                    row = (header.seq if header is not None else 0, _stamp(msg), *got)
                # (record time, seq, header stamp, analysis time, fields...)
                when = timestamp * 1e-9 if time_source == "record" or row[1] == 0.0 else row[1]
                rows[conn.topic].append((timestamp * 1e-9, row[0], row[1], when, *row[2:]))
                callers[conn.topic].append(caller_of[conn.id])
                done += 1
                if progress is not None and done % 20000 == 0:
                    progress(done / total)
        except MappingError:  # a mapped field the messages lack: the mapping is wrong
            raise
        # a damaged chunk (bad lz4, a short record) stops the reading: what came
        # before stands, and the segments it cuts are marked incomplete
        except Exception as error:  # noqa: BLE001
            counts = ", ".join(f"{k} {len(v)}" for k, v in rows.items())
            bag.problems.append(f"{bag.path}: reading stopped early ({error}); kept what was "
                                f"read: {counts} messages")
    finally:
        reader.close()
    arrays = {topic: np.array(data, dtype=float) for topic, data in rows.items() if data}
    # header stamps that are unset (0) take their record time, as the analysis does
    keep = _one_run(bag, {topic: Stream(arr[:, 0], np.where(arr[:, 2] == 0.0, arr[:, 0],
                                                             arr[:, 2]), arr[:, 1],
                                        callers[topic]) for topic, arr in arrays.items()})
    for topic, arr in arrays.items():
        arr = arr[keep[topic]]
        if not len(arr):
            continue
        t, values = _check_times(bag, topic, arr[:, 3], arr[:, 4:])
        name = mapping.ours(topic) or topic
        bag.topics[name] = TopicData(name, t, dict(zip(FIELD_NAMES[types[topic]], values.T, strict=True)))
    if not bag.topics:
        if not arrays:  # (else all of it was left out as a second run, and said so)
            bag.problems.append(f"{bag.path}: holds no message of /velDes, /velDesFil, "
                                "/engine_data or /sim_truth: nothing to analyse")
        return bag
    for topic, label in ((COMMAND, "the commands"), (ENGINE, "the engine data")):
        recorded = any(mapping.ours(bag_topic) == topic for bag_topic in arrays)
        if topic not in bag.topics and not recorded:  # (left out as a second run: said so)
            bag.problems.append(f"{bag.path}: no {topic}" +
                                (" (nor /engine-data)" if topic == ENGINE else "") +
                                f": without {label} this bag cannot be analysed")
    return bag
