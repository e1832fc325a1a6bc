"""engine_sim_node: the DevKit's engine driver and vehicle, simulated.

Subscribes ``velDes`` (geometry_msgs/TwistStamped; the DevKit launch file
remaps it to /velDesFil when the Path Filter runs) and publishes, at
``~rate`` (100 Hz):

* ``engine_data``: as_sim/EngineData, motor speeds (rpm), currents (A) and
  wheel torques. (The paper calls the topic /engine-data; a hyphen is not
  legal in a ROS name and rosbag refuses to record it, hence the underscore.)
* ``measured_velocity``: geometry_msgs/TwistStamped, the vehicle state the
  wheel speeds give (paper §5.1);
* ``sim_truth`` (as_sim/CasterTruth) and ``sim_odom`` (nav_msgs/Odometry):
  the simulator's ground truth, for analysis only.

Params: ``~mass`` and every plant parameter by name (as_sim.params),
``~cmd_timeout`` (0.5 s: an older command stops the vehicle), ``~seed``,
``~caster_angle``; ``~publish_clock`` (false): the node is the clock master,
publishes /clock every ``~clock_period`` (0.005 s) of simulated time and
runs at ``~real_time_factor`` (10; 0 = as fast as it can), so that a whole
DevKit test profile takes seconds; the other nodes run with use_sim_time.
It lets time run only once a publisher of its command topic is connected
(``~wait_for_command_publisher``, 30 s), so that nodes that start slowly miss
no simulated time.
"""
from __future__ import annotations

import math
import threading
import time

import rospy
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock

from as_sim.msg import CasterTruth, EngineData

from .engine_sim import EngineSimulator
from .params import ParameterError, PlantParams



def params_from_ros() -> PlantParams:
    overrides = {}
    if rospy.has_param("~mass"):
        overrides["m"] = rospy.get_param("~mass")
    for name in PlantParams.names():
        if rospy.has_param("~" + name):
            overrides[name] = rospy.get_param("~" + name)
    return PlantParams().with_overrides(**overrides)


class EngineSimNode:
    def __init__(self):
        self.params = params_from_ros()
        self.rate = float(rospy.get_param("~rate", 100.0))
        self.publish_clock = bool(rospy.get_param("~publish_clock", False))
        self.clock_period = float(rospy.get_param("~clock_period", 0.005))
        self.real_time_factor = float(rospy.get_param("~real_time_factor", 10.0))
        self.frame_id = rospy.get_param("~frame_id", "base_link")
        self.lock = threading.Lock()
        # as clock master, simulated time starts at 1 s: zero means "no clock yet"
        start = 1.0 if self.publish_clock else self._wait_for_time()
        self.sim = EngineSimulator(
            self.params, start, float(rospy.get_param("~cmd_timeout", 0.5)),
            int(rospy.get_param("~seed", 1)), float(rospy.get_param("~caster_angle", 0.0)))
        self.engine_pub = rospy.Publisher("engine_data", EngineData, queue_size=20)
        self.measured_pub = rospy.Publisher("measured_velocity", TwistStamped, queue_size=20)
        self.truth_pub = rospy.Publisher("sim_truth", CasterTruth, queue_size=20)
        self.odom_pub = rospy.Publisher("sim_odom", Odometry, queue_size=20)
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=20) \
            if self.publish_clock else None
        self.timed_out_reported = False
        self.sub = rospy.Subscriber("velDes", TwistStamped, self._on_command, queue_size=20,
                                    tcp_nodelay=True)
        rospy.loginfo("%s: %.0f kg, engine data at %g Hz on %s%s", rospy.get_name(),
                      self.params.m, self.rate, self.engine_pub.resolved_name,
                      ", clock master" if self.publish_clock else "")

    @staticmethod
    def _wait_for_time() -> float:
        from fmi_adapter.ros_time import wait_for_ros_time
        return wait_for_ros_time().to_sec()

    def _now(self) -> float:
        return self.sim.time if self.publish_clock else rospy.Time.now().to_sec()

    # ------------------------------------------------------------ command
    def _on_command(self, msg: TwistStamped) -> None:
        with self.lock:
            try:
                self.sim.set_command(msg.twist.linear.x, msg.twist.angular.z, self._now())
            except ValueError as error:
                rospy.logwarn_throttle(1.0, f"{rospy.get_name()}: {error} on "
                                            f"{self.sub.resolved_name}")
                return
            self.timed_out_reported = False

    # ----------------------------------------------------------- publishing
    def _publish(self) -> None:
        sim = self.sim
        if sim.timed_out and not self.timed_out_reported:
            self.timed_out_reported = True
            rospy.logwarn("%s: no command for %.2f s: stopping", rospy.get_name(),
                          sim.cmd_timeout)
        stamp = rospy.Time.from_sec(sim.time)
        r = sim.report()
        msg = EngineData()
        msg.header.stamp = stamp
        msg.header.frame_id = self.frame_id
        msg.speed_left, msg.speed_right = r.speed_left, r.speed_right
        msg.current_left, msg.current_right = r.current_left, r.current_right
        msg.torque_left, msg.torque_right = r.torque_left, r.torque_right
        self.engine_pub.publish(msg)
        v, w = sim.plant.measured_motion()
        measured = TwistStamped()
        measured.header = msg.header
        measured.twist.linear.x, measured.twist.angular.z = v, w
        self.measured_pub.publish(measured)
        s = sim.plant.state
        truth = CasterTruth()
        truth.header = msg.header
        truth.pose.x, truth.pose.y, truth.pose.theta = s.X, s.Y, s.theta
        truth.v, truth.v_y, truth.w = s.u, s.v_y, s.omega
        truth.caster_angle = list(s.phi)
        truth.caster_mode = list(s.mode)
        truth.bore_torque = list(s.T_bore)
        truth.normal_force = list(s.F_N)
        self.truth_pub.publish(truth)
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = "odom"
        odom.child_frame_id = self.frame_id
        odom.pose.pose.position.x, odom.pose.pose.position.y = s.X, s.Y
        odom.pose.pose.orientation.z = math.sin(s.theta / 2.0)
        odom.pose.pose.orientation.w = math.cos(s.theta / 2.0)
        odom.twist.twist.linear.x, odom.twist.twist.linear.y = s.u, s.v_y
        odom.twist.twist.angular.z = s.omega
        self.odom_pub.publish(odom)

    # ------------------------------------------------------------------ run
    def run(self) -> None:
        if self.publish_clock:
            self._run_as_clock_master()
            return
        rospy.Timer(rospy.Duration.from_sec(1.0 / self.rate), self._on_timer)
        rospy.spin()

    def _on_timer(self, event) -> None:
        with self.lock:
            self.sim.advance_to(rospy.Time.now().to_sec())
            self._publish()

    def _run_as_clock_master(self) -> None:
        h = self.params.h
        publish_every = max(1, int(round(1.0 / (self.rate * h))))
        clock_every = max(1, int(round(self.clock_period / h)))
        self.clock_pub.publish(Clock(rospy.Time.from_sec(self.sim.time)))
        deadline = time.monotonic() + float(rospy.get_param("~wait_for_command_publisher", 30.0))
        while self.sub.get_num_connections() == 0 and time.monotonic() < deadline \
                and not rospy.is_shutdown():
            self.clock_pub.publish(Clock(rospy.Time.from_sec(self.sim.time)))
            time.sleep(0.05)
        if self.sub.get_num_connections() == 0:
            rospy.logwarn("%s: no publisher on %s yet; letting time run anyway",
                          rospy.get_name(), self.sub.resolved_name)
        wall_start, k = time.monotonic(), 0
        while not rospy.is_shutdown():
            with self.lock:
                self.sim.advance_to(self.sim.time + h)
                k += 1
                if k % publish_every == 0:
                    self._publish()
            if k % clock_every == 0:
                self.clock_pub.publish(Clock(rospy.Time.from_sec(self.sim.time)))
                if self.real_time_factor > 0.0:
                    ahead = self.plant_time() / self.real_time_factor - \
                        (time.monotonic() - wall_start)
                    if ahead > 0.0:
                        time.sleep(ahead)

    def plant_time(self) -> float:
        return self.sim.plant.t


def main() -> int:
    rospy.init_node("engine_sim")
    try:
        node = EngineSimNode()
    except ParameterError as error:
        rospy.logfatal("%s: %s", rospy.get_name(), error)
        return 1
    node.run()
    return 0
