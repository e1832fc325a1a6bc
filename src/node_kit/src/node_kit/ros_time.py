"""ROS time for the nodes of the stack: waiting for a clock, and what a
header stamp means (:func:`feed_time_ns`).

* :func:`wait_for_ros_time`: under simulated time ROS time is zero until the
  first ``/clock`` arrives, and a model must not start at zero then. A node
  that waits says so after about 2 s, naming ``/use_sim_time`` (a launch that
  died may have left it true on the master), and keeps saying so.

The loop of a node that owns time is node_kit.lockstep_ros.LockstepClock,
its pacing node_kit.pacing.Pacer.
"""
from __future__ import annotations

import time

WAIT_REPORT_AFTER = 2.0  # s of wall time before a node says it waits for /clock
# ROS time this far behind a model means the clock was reset (a simulator or
# `rosbag play --loop` started again), not a race between two callbacks:
# the model restarts there.
CLOCK_RESET_NS = 1_000_000_000
# A header stamp more than this ahead of ROS time is no latency but another
# clock's (a publisher on wall time while the node runs on /clock, a machine
# whose clock is off): fed at such a stamp a message would wait there.
FUTURE_STAMP_NS = 1_000_000_000


def feed_time_ns(topic: str, stamp_ns: int, now_ns: int) -> tuple[int, str | None]:
    """When a message stamped `stamp_ns` that arrived at ROS time `now_ns`
    meets the model: at its stamp, or at its arrival with a warning.

    A stamp within FUTURE_STAMP_NS of ROS time either way is the sample's
    time (the latency of the message undone). One further off is another
    clock's: a past stamp would land in a stretch stepped already (and a
    newer sample hides it), a future one would wait there; either would be
    lost without a word. A zero stamp (not stamped) is fed at its arrival.

    Args:
        topic: the message's topic, for the warning.
        stamp_ns: its header stamp (0: not stamped).
        now_ns: ROS time at its arrival.

    Returns:
        the feed time in ns, and None or the warning to give.
    """
    if not stamp_ns:
        return now_ns, None
    ahead = stamp_ns - now_ns
    if -FUTURE_STAMP_NS <= ahead <= FUTURE_STAMP_NS:
        return stamp_ns, None
    return now_ns, (f"{topic}: stamped {abs(ahead) / 1e9:.3f} s "
                    f"{'after' if ahead > 0 else 'before'} ROS time (use_header_stamp "
                    f"allows {FUTURE_STAMP_NS / 1e9:g} s either way): fed at its arrival "
                    "instead (is it stamped with another clock? with /use_sim_time its "
                    "publisher must stamp in /clock's time)")


def shutting_down() -> bool:
    """Whether rospy's shutdown has begun, its pre-shutdown hooks included.

    ``rospy.is_shutdown()`` turns true only after the pre-shutdown hooks,
    and one of them closes every publisher: a publish in between fails
    while ``is_shutdown()`` still says False.
    """
    import rospy
    return bool(rospy.core.is_shutdown_requested() or rospy.is_shutdown())


def wait_for_ros_time(report_after: float = WAIT_REPORT_AFTER):
    """The current ROS time, once there is one (rospy.Time).

    Under simulated time it is zero until the first /clock arrives. After
    `report_after` seconds of waiting (and every 10 s after), a warning says
    what the node waits for and why. Returns zero time on shutdown.
    """
    import rosgraph
    import rospy
    now = rospy.Time.now()
    start = time.monotonic()
    next_report = start + report_after
    while now.is_zero() and not shutting_down():
        if time.monotonic() >= next_report:
            rospy.logwarn(
                "%s: waiting for /clock for %.0f s: /use_sim_time is true on %s and nobody "
                "publishes /clock. Start the clock master (a simulator with ~publish_clock, "
                "a bag with --clock), or `rosparam set /use_sim_time false` if a finished "
                "launch left it behind.", rospy.get_name(), time.monotonic() - start,
                rosgraph.get_master_uri())
            next_report = time.monotonic() + 10.0
        time.sleep(0.005)
        now = rospy.Time.now()
    return now
