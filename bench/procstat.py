"""CPU share of one core used by a node, read from /proc over a while."""
from __future__ import annotations

import os
import pathlib
import time


def cpu_seconds(pid: int) -> float:
    fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def node_cpu_share(command: list[str], seconds: float, settle: float = 3.0) -> float:
    """Run `command` under a roscore of its own; its CPU time over `seconds`
    of wall time, after `settle` seconds of start-up, as a share of one core."""
    from rosharness import Node, RosMaster
    with RosMaster() as master, Node(master, command) as node:
        time.sleep(settle)
        c0, t0 = cpu_seconds(node.process.pid), time.monotonic()
        time.sleep(seconds)
        c1, t1 = cpu_seconds(node.process.pid), time.monotonic()
        return (c1 - c0) / (t1 - t0)
