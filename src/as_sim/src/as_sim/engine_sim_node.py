"""engine_sim_node: the DevKit's engine driver and vehicle, simulated.

Subscribes ``velDes`` (geometry_msgs/TwistStamped; the DevKit launch file
remaps it to /velDesFil when the Path Filter runs) and publishes, at
``~rate`` (100 Hz):

* ``engine_data``: as_sim/EngineData, motor speeds (rpm), currents (A) and
  wheel torques. (The paper calls the topic /engine-data; a hyphen is not
  legal in a ROS name and rosbag refuses to record it, hence the underscore.)
* ``measured_velocity``: geometry_msgs/TwistStamped, the vehicle state the
  motor speeds give (paper §5.1; with rigid drive trains the wheel speeds);
* ``sim_truth`` (as_sim/CasterTruth) and ``sim_odom`` (nav_msgs/Odometry):
  the simulator's ground truth, for analysis only.

Params (as_sim.engine_sim.NODE_PARAMS, with units and ranges): ``~mass`` and
every plant parameter by name (as_sim.params), ``~cmd_timeout`` (0.5 s: an
older command stops the vehicle), ``~seed``, ``~caster_angle``;
``~publish_clock`` (false): the node is the clock master, publishes /clock
every ``~clock_period`` (0.005 s) of simulated time and runs at
``~real_time_factor`` (10; 0 = as fast as it can), so that a whole DevKit
test profile takes seconds; the other nodes run with use_sim_time. It lets
time run only once a publisher of its command topic is connected
(``~wait_for_command_publisher``, 30 s), and, with ``~wait_for_recorder``
(false), a subscriber of engine_data and of sim_truth, so that nodes that
start slowly miss no simulated time. While commands flow, time runs at most
COMMAND_LEAD * ``~cmd_timeout`` past the last one's arrival and then waits
for the next, up to ``~wait_for_commands`` (1 s) of wall time: a commander
slowed by a loaded machine does not time out, one that ended does not
freeze the simulation.

The node is wiring only: the simulator, its timeout and its report schedule
are as_sim.engine_sim.EngineSimulator; the clock-master loop is
fmi_adapter.ros_time.ClockMaster.
"""
from __future__ import annotations

import math
import threading
import time

import rospy
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry

from as_sim.msg import CasterTruth, EngineData
from fmi_adapter.params import read_params, run_node, warn_unknown
from fmi_adapter.ros_time import (
    ClockMaster,
    CommandTether,
    Pacer,
    shutting_down,
    wait_for_ros_time,
)

from .engine_sim import (
    COMMAND_LEAD,
    NODE_PARAMS,
    TUPLE_PARAMS,
    EngineSimConfig,
    EngineSimulator,
    clock_awaits,
    known_param_names,
)
from .errors import AsSimError, CommandError
from .params import PlantParams

CLOCK_START = 1.0  # s: as clock master, simulated time starts here (zero means "no clock yet")
CATCH_UP_TICKS = 5  # a real-time tick steps at most this many periods' worth of plant time


def config_from_ros() -> EngineSimConfig:
    """The node's private parameters, checked.

    Raises:
        ParameterError, PlantParameterError: the first bad one, named.
    """
    warn_unknown(known_param_names())
    values = read_params(list(NODE_PARAMS) + PlantParams.specs())
    for name in TUPLE_PARAMS:  # lists: checked by PlantParams
        if rospy.has_param("~" + name):
            values[name] = rospy.get_param("~" + name)
    return EngineSimConfig.from_values(values, prefix=rospy.get_name().rstrip("/") + "/")


class EngineSimNode:
    """Topics and timers around an EngineSimulator."""

    def __init__(self) -> None:
        self.config = c = config_from_ros()
        self.name = rospy.get_name()
        self.lock = threading.Lock()
        start = CLOCK_START if c.publish_clock else wait_for_ros_time().to_sec()
        if shutting_down():
            raise rospy.ROSInterruptException("shut down while waiting for /clock")
        self.sim = EngineSimulator(c.params, start, c.cmd_timeout, c.seed, c.caster_angle,
                                   c.rate)
        self.engine_pub = rospy.Publisher("engine_data", EngineData, queue_size=20)
        self.measured_pub = rospy.Publisher("measured_velocity", TwistStamped, queue_size=20)
        self.truth_pub = rospy.Publisher("sim_truth", CasterTruth, queue_size=20)
        self.odom_pub = rospy.Publisher("sim_odom", Odometry, queue_size=20)
        self.tether = CommandTether(COMMAND_LEAD * c.cmd_timeout, c.wait_for_commands) \
            if c.publish_clock and c.wait_for_commands > 0.0 else None
        self.clock = ClockMaster(self._advance, c.clock_period, c.real_time_factor,
                                 CLOCK_START, self.name, self.tether) if c.publish_clock else None
        self.sub = rospy.Subscriber("velDes", TwistStamped, self._on_command, queue_size=20,
                                    tcp_nodelay=True)
        self.pacer: Pacer | None = None  # real-time mode: judges plant time against ROS time
        self._tick_time = 0.0             # the ROS time of the current timer tick, s
        self.max_steps = 1
        rospy.loginfo("%s: %.0f kg, engine data at %g Hz on %s%s", self.name, c.params.m,
                      c.rate, self.engine_pub.resolved_name,
                      ", clock master" if c.publish_clock else "")

    def _now(self) -> float:
        return self.sim.time if self.clock is not None else rospy.Time.now().to_sec()

    # ------------------------------------------------------------ command
    def _on_command(self, msg: TwistStamped) -> None:
        with self.lock:
            try:
                now = self._now()
                self.sim.set_command(msg.twist.linear.x, msg.twist.angular.z, now)
                if self.tether is not None:
                    self.tether.arrived(now)
            except CommandError as error:
                rospy.logwarn_throttle(1.0, f"{self.name}: {error} on {self.sub.resolved_name}")

    # ----------------------------------------------------------- publishing
    def _publish(self) -> None:
        notice = self.sim.timeout_notice(time.monotonic())
        if notice:
            rospy.logwarn("%s: %s", self.name, notice)
        if self.sim.clock_reset is not None:
            (before, after), self.sim.clock_reset = self.sim.clock_reset, None
            rospy.logwarn("%s: ROS time jumped back from %.3f s to %.3f s: the vehicle goes on "
                          "from there, stopped until the next command", self.name, before, after)
        r = self.sim.report()
        msg = EngineData()
        msg.header.stamp = rospy.Time.from_sec(r.t)
        msg.header.frame_id = self.config.frame_id
        msg.speed_left, msg.speed_right = r.speed_left, r.speed_right
        msg.current_left, msg.current_right = r.current_left, r.current_right
        msg.torque_left, msg.torque_right = r.torque_left, r.torque_right
        self.engine_pub.publish(msg)
        measured = TwistStamped()
        measured.header = msg.header
        measured.twist.linear.x, measured.twist.angular.z = self.sim.measured()
        self.measured_pub.publish(measured)
        s = self.sim.truth()
        truth = CasterTruth()
        truth.header = msg.header
        truth.pose.x, truth.pose.y, truth.pose.theta = s.x, s.y, s.theta
        truth.v, truth.v_y, truth.w = s.v, s.v_y, s.w
        truth.caster_angle, truth.caster_mode = s.caster_angle, s.caster_mode
        truth.bore_torque, truth.normal_force = s.bore_torque, s.normal_force
        self.truth_pub.publish(truth)
        odom = Odometry()
        odom.header.stamp = msg.header.stamp
        odom.header.frame_id = "odom"
        odom.child_frame_id = self.config.frame_id
        odom.pose.pose.position.x, odom.pose.pose.position.y = s.x, s.y
        odom.pose.pose.orientation.z = math.sin(s.theta / 2.0)
        odom.pose.pose.orientation.w = math.cos(s.theta / 2.0)
        odom.twist.twist.linear.x, odom.twist.twist.linear.y = s.v, s.v_y
        odom.twist.twist.angular.z = s.w
        self.odom_pub.publish(odom)

    # ------------------------------------------------------------------ run
    def run(self) -> None:
        """As clock master: hold time until a command publisher (and, with
        ~wait_for_recorder, the recorder) is there, then let it run; otherwise:
        a timer at ~rate on ROS time. Until shutdown."""
        if self.clock is not None:
            heard = (self.engine_pub, self.truth_pub) if self.config.wait_for_recorder else ()
            self.clock.hold_until(
                lambda: clock_awaits(self.sub.resolved_name, self.sub.get_num_connections(),
                                     {p.resolved_name: p.get_num_connections() for p in heard}),
                self.config.wait_for_command_publisher)
            self.clock.run()
            return
        period = 1.0 / self.config.rate
        self.max_steps = max(1, math.ceil(CATCH_UP_TICKS * period / self.config.params.h))
        # reset: a clock set back must not end the timer thread
        rospy.Timer(rospy.Duration.from_sec(period), self._on_timer, reset=True)
        rospy.spin()

    def _advance(self, t: float) -> bool:
        with self.lock:
            self.sim.advance_to(t, on_report=self._publish)
        return True

    def _on_timer(self, event: rospy.timer.TimerEvent) -> None:
        now = rospy.Time.now().to_sec()
        with self.lock:
            self.sim.advance_to(now, max_steps=self.max_steps)
            self._publish()
            self._tick_time = now
            if self.pacer is None:  # judges the plant's time against ROS time, never sleeps
                self.pacer = Pacer(1.0, clock=lambda: self._tick_time, sleep=lambda _: None,
                                   report=lambda m: rospy.logwarn("%s: %s", self.name, m))
            self.pacer.pace(self.sim.time)


def main() -> int:
    """The node's entry point; the exit status (1: bad parameters, one FATAL line)."""
    return run_node("engine_sim", EngineSimNode, lambda node: node.run(), errors=(AsSimError,))
