"""Prints the simulated time of /clock, one line per 0.05 s of it, so that a
fault test can pick its moment in the profile. Started by faultrun.py under
the launch's master; ends on SIGINT/SIGTERM (or when the master goes)."""
from __future__ import annotations

import sys

import rospy
from rosgraph_msgs.msg import Clock


def main() -> int:
    """Subscribe /clock and print its time (s) as it advances."""
    rospy.init_node("fault_clock_probe", anonymous=True)
    last = [-1.0]

    def on_clock(msg: Clock) -> None:
        t = msg.clock.to_sec()
        if t - last[0] >= 0.05:
            last[0] = t
            print(f"{t:.3f}", flush=True)

    rospy.Subscriber("/clock", Clock, on_clock, queue_size=1)
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
