"""The ROS shell of the FMI-Adapter: any FMU as a node.

The contract of the C++ ``fmi_adapter_node``: private params ``~fmu_path``
(required), ``~step_size`` (default: the FMU's), ``~update_period``
(default 0.01 s); one subscriber per FMU input and one publisher per output
in the node's private namespace under the rosified name; every variable
initialised from the private param of its rosified name; a ROS timer that
runs ``do_steps_until(now)``. Also:

* ``~interpolate_input`` (true), ``~interface`` ("" = co-simulation where
  offered), ``~honour_stop_time`` (false: on reaching it the node ends).
* ``~clock_master`` (false): the node owns time. It publishes ``/clock``
  and runs its FMU as fast as it can (or at ``~real_time_factor`` times real
  time), so that a launch file of FMU nodes with ``use_sim_time`` runs faster
  than real time.

Real variables travel as std_msgs/Float64, Integer as std_msgs/Int32,
Boolean as std_msgs/Bool. A NaN or infinite input is refused with a warning
and the last good value holds.
"""
from __future__ import annotations

import threading
import time

import rospy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Bool, Float64, Int32

from .adapter import FMIAdapter
from .errors import FMIAdapterError, VariableUsageError
from .fmu_instance import BOOLEAN, INTEGER, REAL

MESSAGE_OF_KIND = {REAL: Float64, INTEGER: Int32, BOOLEAN: Bool}


class FMIAdapterNode:
    """Builds the adapter from private params and wires topics and the timer."""

    def __init__(self):
        fmu_path = rospy.get_param("~fmu_path", None)
        if not fmu_path:
            raise FMIAdapterError(f"parameter {rospy.resolve_name('~fmu_path')} is required: "
                                  "the FMU file to run")
        self.update_period = float(rospy.get_param("~update_period", 0.01))
        if not self.update_period > 0.0:
            raise FMIAdapterError(f"~update_period = {self.update_period} must be > 0")
        interface = rospy.get_param("~interface", "") or None
        self.adapter = FMIAdapter(
            fmu_path, float(rospy.get_param("~step_size", 0.0)),
            bool(rospy.get_param("~interpolate_input", True)), interface=interface,
            honour_stop_time=bool(rospy.get_param("~honour_stop_time", False)),
            instance_name=rospy.get_name())
        self.lock = threading.Lock()
        self.clock_master = bool(rospy.get_param("~clock_master", False))
        self.real_time_factor = float(rospy.get_param("~real_time_factor", 0.0))
        applied = self.adapter.initialize_from_ros_parameters("~")
        if applied:
            rospy.loginfo("%s: initial values from parameters: %s", rospy.get_name(), applied)

        a = self.adapter
        self.outputs = []
        for name in a.get_output_variable_names():
            kind = a.get_variable_kind(name)
            if kind is None:
                rospy.logwarn("output %r has a type without a message; not published", name)
                continue
            pub = rospy.Publisher("~" + a.rosify_name(name), MESSAGE_OF_KIND[kind],
                                  queue_size=10)
            self.outputs.append((name, pub, MESSAGE_OF_KIND[kind]))
        self.subscribers = []
        for name in a.get_input_variable_names():
            kind = a.get_variable_kind(name)
            if kind is None:
                rospy.logwarn("input %r has a type without a message; not subscribed", name)
                continue
            self.subscribers.append(rospy.Subscriber(
                "~" + a.rosify_name(name), MESSAGE_OF_KIND[kind], self._on_input,
                callback_args=name, queue_size=100))
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10) if self.clock_master \
            else None

    # ------------------------------------------------------------ callbacks
    def _on_input(self, msg, name: str) -> None:
        with self.lock:
            try:
                self.adapter.set_input_value(name, rospy.Time.now(), msg.data)
            except VariableUsageError as error:
                rospy.logwarn_throttle(1.0, f"{rospy.get_name()}: {error}; "
                                            "the last good value holds")

    def _publish_outputs(self) -> None:
        for name, pub, msg_type in self.outputs:
            pub.publish(msg_type(self.adapter.get_output_value(name)))

    def _advance(self, now: rospy.Time) -> bool:
        """Step to `now` and publish; False once the node should end."""
        with self.lock:
            try:
                self.adapter.do_steps_until(now)
            except FMIAdapterError as error:
                rospy.logerr_throttle(1.0, f"{rospy.get_name()}: {error}")
                return True
            self._publish_outputs()
            if self.adapter.reached_stop_time:
                rospy.loginfo("%s: the FMU reached its stop time", rospy.get_name())
                return False
        return True

    # ------------------------------------------------------------------ run
    def run(self) -> None:
        if self.clock_master:
            self._run_as_clock_master()
            return
        start = wait_for_ros_time()
        with self.lock:
            self.adapter.exit_initialization_mode(start)
            self._publish_outputs()
        self.timer = rospy.Timer(rospy.Duration.from_sec(self.update_period), self._on_timer)
        rospy.spin()

    def _on_timer(self, event) -> None:
        if not self._advance(rospy.Time.now()):
            self.timer.shutdown()
            rospy.signal_shutdown("FMU stop time reached")

    def _run_as_clock_master(self) -> None:
        period = rospy.Duration.from_sec(self.update_period)
        sim = rospy.Time(0, 1)  # not zero: zero means "no clock yet" to other nodes
        self.clock_pub.publish(Clock(sim))
        with self.lock:
            self.adapter.exit_initialization_mode(sim)
            self._publish_outputs()
        wall_start = time.monotonic()
        while not rospy.is_shutdown():
            sim = sim + period
            if not self._advance(sim):
                break
            self.clock_pub.publish(Clock(sim))
            if self.real_time_factor > 0.0:
                ahead = (sim.to_sec() / self.real_time_factor) - (time.monotonic() - wall_start)
                if ahead > 0:
                    time.sleep(ahead)


def wait_for_ros_time() -> rospy.Time:
    """ROS time, once there is one: under simulated time it is zero until
    the first /clock arrives, and an FMU must not start at zero then."""
    now = rospy.Time.now()
    while now.is_zero() and not rospy.is_shutdown():
        time.sleep(0.005)
        now = rospy.Time.now()
    return now


def main() -> int:
    rospy.init_node("fmi_adapter_node")
    try:
        node = FMIAdapterNode()
    except FMIAdapterError as error:
        rospy.logfatal("%s: %s", rospy.get_name(), error)
        return 1
    try:
        node.run()
    finally:
        node.adapter.close()
    return 0
