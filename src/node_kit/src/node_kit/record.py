"""lockstep_record: ``rosbag record`` that takes part in a lockstep run.

  rosrun node_kit lockstep_record -o PREFIX [--lz4] [--chunksize KB] TOPIC...

Writes ``PREFIX_YYYY-MM-DD-HH-MM-SS.bag`` as ``rosbag record -o`` names it
(``.bag.active`` while it records, renamed when it ends), each message as it
came (its bytes, its publisher's connection header), in chunks of
``--chunksize`` KB: a recorder killed with -9 loses at most its open chunk,
and the ``.active`` file is reindexed as rosbag's own.

In a lockstep run (node_kit.lockstep_ros: named in /lockstep/participants)
it counts what it wrote, so that time moves only once the bag has each
tick's messages: a loaded machine cannot make a recording lose one. A
message whose type begins with a header is recorded at its header stamp
there, the tick it was made at (the same in every run); otherwise, and
outside lockstep, at ROS time of arrival, as rosbag does.
"""
from __future__ import annotations

import argparse
import os
import struct
import sys
import time
from typing import Any


class RecordError(Exception):
    """The recorder cannot record: a bad option, a folder it cannot write."""


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The command line (ROS remappings and __name left out by the caller).

    Raises:
        RecordError: a bad option, naming it.
    """
    parser = argparse.ArgumentParser(prog="lockstep_record", description=__doc__.split("\n")[0])
    parser.add_argument("topics", nargs="+", metavar="TOPIC", help="the topics to record")
    parser.add_argument("-o", "--output-prefix", required=True, metavar="PREFIX",
                        help="the bag is PREFIX_<date>.bag")
    parser.add_argument("--lz4", action="store_true", help="compress the chunks with LZ4")
    parser.add_argument("--chunksize", type=int, default=768, metavar="KB",
                        help="chunk size in KB (768, as rosbag record)")
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:
        raise RecordError("bad command line (see above)") from stop
    if not 1 <= args.chunksize <= 1024 * 1024:
        raise RecordError(f"--chunksize {args.chunksize} is invalid: give KB in [1, 1048576]")
    folder = os.path.dirname(os.path.abspath(args.output_prefix))
    if not os.path.isdir(folder):
        raise RecordError(f"-o {args.output_prefix}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise RecordError(f"-o {args.output_prefix}: the folder {folder} is not writable")
    return args


def bag_name(prefix: str, wall: float | None = None) -> str:
    """PREFIX_YYYY-MM-DD-HH-MM-SS.bag, as rosbag record -o names it."""
    return f"{prefix}_{time.strftime('%Y-%m-%d-%H-%M-%S', time.localtime(wall))}.bag"


def begins_with_header(definition: str) -> bool:
    """Whether a message definition's first field is a std_msgs/Header."""
    first = next((line.split() for line in definition.splitlines()
                  if line.strip() and not line.lstrip().startswith("#")), [])
    return first[:1] in (["Header"], ["std_msgs/Header"])


def header_stamp_ns(data: bytes) -> int | None:
    """The header stamp of a serialised message that begins with a
    std_msgs/Header (uint32 seq, then time stamp), in ns; None if too short."""
    if len(data) < 12:
        return None
    secs, nsecs = struct.unpack_from("<II", data, 4)
    return secs * 1_000_000_000 + nsecs


class Recorder:
    """The bag and what goes into it.

    Args:
        path: the bag's final path (written as path + ".active" until close).
        compression: "none" or "lz4".
        chunk_kb: chunk threshold, KB.
        use_stamps: record a message with a header at its stamp.
    """

    def __init__(self, path: str, compression: str = "none", chunk_kb: int = 768,
                 use_stamps: bool = False):
        import rosbag
        self.path = path
        self.active = path + ".active"
        self.use_stamps = use_stamps
        self.bag = rosbag.Bag(self.active, "w", compression=compression,
                              chunk_threshold=chunk_kb * 1024)
        self.count = 0
        self._stamped: dict[str, bool] = {}  # by type: does it begin with a header?

    def write(self, topic: str, msg: Any, now_ns: int) -> None:
        """Write a rospy.AnyMsg as it came, at its stamp or `now_ns`."""
        import rospy
        header = msg._connection_header
        data = msg._buff
        t_ns = now_ns
        if self.use_stamps:
            stamped = self._stamped.get(header["type"])
            if stamped is None:  # the definition read once per type, not per message
                stamped = self._stamped[header["type"]] = begins_with_header(
                    header.get("message_definition", ""))
            stamp = header_stamp_ns(data) if stamped else None
            if stamp is not None:
                t_ns = stamp
        self.bag.write(topic, (header["type"], data, header["md5sum"], None, None),
                       t=rospy.Time(nsecs=t_ns), raw=True, connection_header=header)
        self.count += 1

    def close(self) -> None:
        """Write the index and rename the bag to its final name."""
        if self.bag is not None:
            self.bag.close()
            self.bag = None
            os.replace(self.active, self.path)


def main(argv: list[str] | None = None) -> int:
    """The node's entry point; the exit status (1: it cannot record)."""
    import threading

    import rospy

    from .lockstep_ros import join
    argv = rospy.myargv(sys.argv)[1:] if argv is None else argv
    try:
        args = parse_args(argv)
    except RecordError as error:
        print(f"lockstep_record: {error}", file=sys.stderr)
        return 1
    rospy.init_node("record", anonymous=False, disable_signals=False)
    kit = join()
    path = bag_name(args.output_prefix)
    try:
        recorder = Recorder(path, "lz4" if args.lz4 else "none", args.chunksize,
                            use_stamps=kit.lockstep)
    except (OSError, ValueError) as error:
        rospy.logfatal("%s: cannot write %s: %s", rospy.get_name(), path, error)
        return 1
    closing = threading.Lock()

    def on_message(msg: Any, topic: str) -> None:
        with closing:
            if recorder.bag is not None:
                recorder.write(topic, msg, kit.now_ns())

    for topic in args.topics:
        kit.subscriber(topic, rospy.AnyMsg, on_message,
                       callback_args=rospy.resolve_name(topic), queue_size=1000)
    kit.ready()
    rospy.loginfo("%s: recording %s into %s", rospy.get_name(),
                  ", ".join(rospy.resolve_name(t) for t in args.topics), path)

    def close() -> None:
        with closing:
            recorder.close()
    rospy.on_shutdown(close)
    rospy.spin()
    close()
    rospy.loginfo("%s: %d messages in %s", rospy.get_name(), recorder.count, path)
    return 0
