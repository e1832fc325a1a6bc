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
every ``~clock_period`` (0.01 s) of simulated time and runs at
``~real_time_factor`` (10; 0 = as fast as the chain goes). In a lockstep
run (the launch names the chain's nodes in ``/lockstep/participants``:
node_kit.lockstep_ros) time moves past a tick only once every node of the
chain has done its part of it and the commands of the tick have reached the
vehicle: a command applies from the tick it was published at, whatever the
machine's load. Without lockstep, time waits at its start until a publisher
of the command topic is connected (``~wait_for_command_publisher``, 30 s)
and then runs at its factor.

The node is wiring only: the simulator, its timeout and its report schedule
are as_sim.engine_sim.EngineSimulator; the clock master's loop is
node_kit.lockstep_ros.LockstepClock.
"""
from __future__ import annotations

import math
import time

import rospy
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry

from as_sim.msg import CasterTruth, EngineData
from node_kit.lockstep import LockstepError
from node_kit.lockstep_ros import FreeRunning, LockstepClock
from node_kit.pacing import Pacer
from node_kit.params import read_params, run_node, warn_unknown
from node_kit.ros_time import shutting_down, wait_for_ros_time

from .engine_sim import (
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
        start = CLOCK_START if c.publish_clock else wait_for_ros_time().to_sec()
        if shutting_down():
            raise rospy.ROSInterruptException("shut down while waiting for /clock")
        self.sim = EngineSimulator(c.params, start, c.cmd_timeout, c.seed, c.caster_angle,
                                   c.rate)
        # as clock master the topics are the master's part of a lockstep run
        self.clock = LockstepClock(self._advance, c.clock_period, c.real_time_factor,
                                   CLOCK_START, self.name) if c.publish_clock else None
        kit = self.clock.kit if self.clock is not None else FreeRunning()
        self.lock = kit.lock  # one lock for the callbacks and the clock's steps
        self.engine_pub = kit.publisher("engine_data", EngineData, queue_size=20)
        self.measured_pub = kit.publisher("measured_velocity", TwistStamped, queue_size=20)
        self.truth_pub = kit.publisher("sim_truth", CasterTruth, queue_size=20)
        self.odom_pub = kit.publisher("sim_odom", Odometry, queue_size=20)
        self.sub = kit.subscriber("velDes", TwistStamped, self._on_command, queue_size=20,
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
        msg.header.stamp = rospy.Time(nsecs=round(r.t * 1e9))  # on the grid: from_sec truncates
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
        """As clock master: tick (in lockstep once the chain has started, else
        once a command publisher is there) until the run ends, then wait for
        shutdown; otherwise: a timer at ~rate on ROS time. Until shutdown."""
        if self.clock is not None:
            self.clock.run(hold=lambda: clock_awaits(self.sub.resolved_name,
                                                     self.sub.get_num_connections()),
                           hold_for=self.config.wait_for_command_publisher)
            rospy.spin()  # time has ended: the run ends with the launch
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
    return run_node("engine_sim", EngineSimNode, lambda node: node.run(), errors=(AsSimError, LockstepError))
