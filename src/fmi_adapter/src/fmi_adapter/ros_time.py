"""ROS time for the nodes of the stack: waiting for a clock, and owning it.

Two things every node that runs a model needs, in one place:

* :func:`wait_for_ros_time`: under simulated time ROS time is zero until the
  first ``/clock`` arrives, and a model must not start at zero then. A node
  that waits says so after about 2 s, naming ``/use_sim_time`` (a launch that
  died may have left it true on the master), and keeps saying so.
* :class:`ClockMaster`: the loop of a node that owns time. It advances the
  model by a fixed period of simulated time, publishes ``/clock``, and keeps
  to a real-time factor (0: as fast as it can). Slower than asked is said,
  throttled, with the figures. With a :class:`CommandTether` it does not run
  away from a commander that stalls.

The pacing (:class:`Pacer`) and the tether are plain Python with an
injectable wall clock, so tests drive them without a master.
"""
from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

WAIT_REPORT_AFTER = 2.0  # s of wall time before a node says it waits for /clock
# ROS time this far behind a model means the clock was reset (a simulator or
# `rosbag play --loop` started again), not a race between two callbacks:
# the model restarts there.
CLOCK_RESET_NS = 1_000_000_000
# A header stamp more than this ahead of ROS time is no latency but another
# clock's (a publisher on wall time while the node runs on /clock, a machine
# whose clock is off): fed at such a stamp a message would wait there.
FUTURE_STAMP_NS = 1_000_000_000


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


class Pacer:
    """Keeps simulated time at `real_time_factor` times wall time and tells
    when it cannot.

    Args:
        real_time_factor: > 0: simulated seconds per wall second; 0: no pacing.
        clock: the wall clock (time.monotonic; tests inject their own).
        sleep: how to wait (time.sleep).
        report: called with a message when the loop falls behind, at most
            every `report_period` wall seconds.
    """

    def __init__(self, real_time_factor: float, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep,
                 report: Callable[[str], None] | None = None, report_period: float = 5.0):
        if not real_time_factor >= 0.0:
            raise ValueError(f"real_time_factor {real_time_factor} must be >= 0")
        self.real_time_factor = real_time_factor
        self._clock, self._sleep, self._report = clock, sleep, report
        self._report_period = report_period
        self._wall_start = clock()
        self._sim_start: float | None = None
        self._last_report = self._wall_start
        self.behind = 0.0  # s of wall time behind the asked pace, at the last check

    def pace(self, sim_time: float) -> None:
        """Wait until wall time allows `sim_time`; report when behind."""
        if self._sim_start is None:
            self._sim_start = sim_time
        if self.real_time_factor <= 0.0:
            return
        elapsed_sim = sim_time - self._sim_start
        now = self._clock()
        ahead = elapsed_sim / self.real_time_factor - (now - self._wall_start)
        if ahead > 0.0:
            self.behind = 0.0
            self._sleep(ahead)
            return
        self.behind = -ahead
        # behind by more than a tenth of the elapsed wall time: it cannot keep up
        wall = now - self._wall_start
        if self._report and wall > 1.0 and self.behind > 0.1 * wall \
                and now - self._last_report >= self._report_period:
            self._last_report = now
            achieved = elapsed_sim / wall if wall > 0 else 0.0
            self._report(f"falling behind: {achieved:.2f}x real time instead of "
                         f"{self.real_time_factor:g}x ({self.behind:.1f} s behind after "
                         f"{wall:.1f} s)")


class CommandTether:
    """Keeps a clock master's simulated time within `lead` s of the last
    command's arrival, while commands flow.

    A clock master runs simulated time at its own pace; a commander on a
    loaded machine may fall behind it, and then the engine driver sees its
    command grow stale in simulated time and stops the vehicle mid-profile
    (its ``cmd_timeout``), although nothing failed. So time waits, in wall
    time, for the next command, but only `patience` wall seconds: a commander
    that ended or died must not freeze the simulation. Once waited out, time
    runs free (and the timeout stops the vehicle) until a command arrives
    again. Before the first command nothing is held.

    Args:
        lead: simulated s time may run past the last command's arrival (> 0).
        patience: wall s to wait for a command before time runs on (>= 0;
            0: never wait).
        clock: the wall clock (time.monotonic; tests inject their own).
        sleep: how to wait (time.sleep).
        poll: wall s between looks while waiting.

    Raises:
        ValueError: a lead or patience out of range.
    """

    def __init__(self, lead: float, patience: float, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep, poll: float = 0.001):
        if not (math.isfinite(lead) and lead > 0.0):
            raise ValueError(f"command lead {lead} must be > 0 s")
        if not (math.isfinite(patience) and patience >= 0.0):
            raise ValueError(f"command patience {patience} must be >= 0 s")
        self.lead, self.patience = lead, patience
        self._clock, self._sleep, self._poll = clock, sleep, poll
        self._lock = threading.Lock()
        self._arrival: float | None = None   # simulated time of the last command
        self._given_up: float | None = None  # the arrival after which time was let run
        self.waited = 0.0   # wall s spent waiting, in all
        self.gave_up = 0    # times the patience ran out

    def arrived(self, sim_time: float) -> None:
        """Note a command arriving at simulated time `sim_time` (any thread)."""
        with self._lock:
            self._arrival = sim_time

    def holds(self, t: float) -> bool:
        """Whether advancing to simulated time `t` must wait for a command."""
        with self._lock:
            return (self._arrival is not None and self._arrival != self._given_up
                    and t - self._arrival > self.lead * (1.0 + 1e-9))

    def wait(self, t: float, stop: Callable[[], bool] = lambda: False) -> bool:
        """Return once time may advance to `t`: a command came, `stop()` is
        true, or `patience` wall s passed. True if the patience ran out (the
        commander is taken as gone until its next command)."""
        if not self.holds(t):
            return False
        began = self._clock()
        try:
            while self.holds(t) and not stop():
                if self._clock() - began >= self.patience:
                    with self._lock:
                        self._given_up = self._arrival
                    self.gave_up += 1
                    return True
                self._sleep(self._poll)
            return False
        finally:
            self.waited += self._clock() - began


class ClockMaster:
    """The loop of a node that owns ROS time.

    Args:
        advance: called with each new simulated time (seconds); runs the
            model to it and publishes what is due. Returns False to end.
        period: simulated seconds between /clock messages.
        real_time_factor: see :class:`Pacer`.
        start: the first simulated time (not zero: zero means "no clock yet").
        name: the node, for messages.
        tether: if given, time waits for the commander (:class:`CommandTether`).

    Raises:
        ValueError: a period or start time out of range.
    """

    def __init__(self, advance: Callable[[float], bool], period: float,
                 real_time_factor: float, start: float = 1.0, name: str = "clock master",
                 tether: CommandTether | None = None):
        import rospy
        from rosgraph_msgs.msg import Clock
        if not period > 0.0:
            raise ValueError(f"clock period {period} must be > 0 s")
        if not start > 0.0:
            raise ValueError(f"start time {start} must be > 0 s")
        self._rospy, self._Clock = rospy, Clock
        self.advance, self.period, self.start = advance, period, start
        self.real_time_factor = real_time_factor
        self.name = name
        self.tether = tether
        self.pub = rospy.Publisher("/clock", Clock, queue_size=20)
        self.time = start

    def publish(self) -> None:
        """Publish the current simulated time on /clock."""
        # Rounded to the nanosecond: Time.from_sec truncates, and 1 + 3 * 0.05
        # would go out as 1.149999999 s, off the period's grid.
        self.pub.publish(self._Clock(self._rospy.Time(0, int(round(self.time * 1e9)))))

    def hold_until(self, awaited: Callable[[], str | None], timeout: float,
                   settle: float = 0.0) -> bool:
        """Publish the start time until nothing is `awaited()` any more (it
        returns what the clock still waits for, None when ready) or `timeout`
        wall seconds; True if ready. Warns, naming what was missing, when it
        lets time run without. Once ready, hold `settle` wall seconds more: the
        other end of a new connection (a publisher polling for its subscriber)
        may see it a poll later, and should still find time at its start."""
        rospy = self._rospy
        deadline = time.monotonic() + timeout
        while awaited() is not None and time.monotonic() < deadline and not shutting_down():
            self.publish()
            time.sleep(0.05)
        missing = awaited()
        if missing is None:
            settled = time.monotonic() + settle
            while time.monotonic() < settled and not shutting_down():
                self.publish()
                time.sleep(0.05)
            return True
        if not shutting_down():
            rospy.logwarn("%s: still no %s after %g s; letting time run anyway", self.name,
                          missing, timeout)
        return False

    def run(self) -> None:
        """Advance and publish until shutdown or until `advance` says stop."""
        rospy = self._rospy
        pacer = Pacer(self.real_time_factor,
                      report=lambda m: rospy.logwarn("%s: %s", self.name, m))
        k = 0
        self.publish()
        while not shutting_down():
            k += 1
            t = self.start + k * self.period  # by multiplication: no drift
            if self.tether is not None and self.tether.wait(t, stop=shutting_down):
                rospy.logwarn("%s: no command for %g s of wall time: letting time run (the "
                              "command timeout stops the vehicle)", self.name,
                              self.tether.patience)
            if not self.advance(t):
                break
            self.time = t
            self.publish()
            pacer.pace(t)
