"""path_filter_node: /velDes -> PathFilter.fmu (through FMIAdapter) -> /velDesFil.

What the paper's node does (§4.3): each TwistStamped on ``velDes`` feeds
``twist.linear.x`` and ``twist.angular.z`` to the FMU at the time the message
arrives (``~use_header_stamp``: at its stamp), runs the FMU to the current ROS
time and publishes ``velDesFil`` (stamp: the time the FMU reached; frame_id
kept). The watchdog (``~timeout``), the fixed rate (``~rate``), the A/B
switch (``~enabled``), the tuning through dynamic_reconfigure and the restart
on a clock reset are path_filter.runner's: this shell reads the parameters
(README.md lists them), wires topics, a timer and dynamic_reconfigure, and
serialises the callbacks, which rospy runs in several threads. With
``~estimator:=measured`` (the feedback filter) it also subscribes
``measured_velocity`` (TwistStamped: the vehicle's motion from its driven
wheels' speeds) and says when none comes.
"""
from __future__ import annotations

import gc

import rospy
from geometry_msgs.msg import TwistStamped

from fmi_adapter import FMIAdapterError
from node_kit.lockstep import LockstepError
from node_kit.lockstep_ros import join
from node_kit.params import read_params, run_node, warn_unknown
from node_kit.ros_time import shutting_down, wait_for_ros_time

from .parameters import ESTIMATORS, TUNING, PathFilterError
from .paths import default_fmu_path
from .runner import NODE_PARAMS, NS, ROS_FILTER_PARAMS, Output, PathFilterRunner, RunnerSettings

_LOG = {"info": rospy.loginfo, "warn": rospy.logwarn, "error": rospy.logerr}


class PathFilterNode:
    """The ROS shell around a PathFilterRunner.

    Raises:
        ParameterError, PathFilterError, FMIAdapterError (FMUNotFoundError among them):
            at start, for run_node to report in one line.
        rospy.ROSInterruptException: shut down while waiting for ROS time.
    """

    def __init__(self):
        name = rospy.get_name()
        values = read_params(NODE_PARAMS + ROS_FILTER_PARAMS)
        warn_unknown([spec.name for spec in NODE_PARAMS + ROS_FILTER_PARAMS])
        values["estimator"] = ESTIMATORS[values["estimator"]]
        node_values = {spec.name: values[spec.name] for spec in NODE_PARAMS}
        settings = RunnerSettings(**{**node_values,
                                     "fmu_path": node_values["fmu_path"] or default_fmu_path()},
                                  instance_name=name, param_prefix=name.rstrip("/") + "/")
        start = wait_for_ros_time()
        if start.is_zero():
            raise rospy.ROSInterruptException("shut down while waiting for ROS time")
        # in a lockstep run: counted topics, the timer on the run's ticks, and
        # a command handled at its tick (or its stamp, when it came first)
        self.kit = join()
        self.lock = self.kit.lock
        self.now_ns = self.kit.now_ns
        self.header_stamps = settings.use_header_stamp
        self.runner = PathFilterRunner(
            settings, {spec.name: values[spec.name] for spec in ROS_FILTER_PARAMS},
            start.to_nsec(), log=lambda level, message: _LOG[level]("%s: %s", name, message))
        try:
            self.pub = self.kit.publisher("velDesFil", TwistStamped, queue_size=10)
            self.out_msg = TwistStamped()  # one message, reused: publish serialises it at once
            # tcp_nodelay: a control path must not wait for Nagle's algorithm (up to 40 ms)
            self.sub = self.kit.subscriber("velDes", TwistStamped, self._on_command,
                                           queue_size=10, tcp_nodelay=True)
            self.measured_sub = None
            if self.runner.measured:
                self.measured_sub = self.kit.subscriber("measured_velocity", TwistStamped,
                                                        self._on_measured, queue_size=10,
                                                        tcp_nodelay=True)
            from dynamic_reconfigure.server import Server

            from path_filter.cfg import PathFilterConfig
            self.reconfigure = Server(PathFilterConfig, self._on_reconfigure)
            # a clock set back does not end it (and the watchdog)
            self.timer = self.kit.every(settings.timer_period(), self._on_timer)
            self.kit.ready()
        except BaseException:
            self.runner.close()
            raise
        # What start made (rospy, the FMU's description) lives as long as the
        # node: the collector, which may run inside a command's callback,
        # need not walk it again and again.
        gc.freeze()
        rospy.loginfo("%s: %s, filter %s, estimator %s, %s; %s", name, settings.fmu_path,
                      "on" if self.runner.enabled else "off (pass-through)",
                      f"measured (from {rospy.resolve_name('measured_velocity')})"
                      if self.runner.measured else "paper",
                      f"{settings.rate:g} Hz" if settings.rate > 0 else "published per command",
                      ", ".join(f"{k}={v:g}" for k, v in self.runner.values.items()))

    def _publish(self, out: Output) -> None:
        msg = self.out_msg
        msg.header.stamp.secs, msg.header.stamp.nsecs = divmod(out[2], NS)
        msg.header.frame_id = self.runner.frame_id
        msg.twist.linear.x = out[0]
        msg.twist.angular.z = out[1]
        try:
            self.pub.publish(msg)
        except rospy.ROSException:
            # a command's callback racing the shutdown, which closes the topic
            # first: the end asked for (rospy would print it as a traceback)
            if not shutting_down():
                raise

    def _on_command(self, msg: TwistStamped) -> None:
        twist = msg.twist
        stamp = msg.header.stamp.to_nsec() if self.header_stamps else 0
        with self.lock:  # ROS time read under it: the timer may just have stepped
            out = self.runner.command(self.now_ns(msg.header.stamp), twist.linear.x,
                                      twist.angular.z, stamp, msg.header.frame_id)
            if out is not None:
                self._publish(out)

    def _on_measured(self, msg: TwistStamped) -> None:
        stamp = msg.header.stamp.to_nsec() if self.header_stamps else 0
        with self.lock:
            self.runner.measured_velocity(self.now_ns(msg.header.stamp), msg.twist.linear.x,
                                          msg.twist.angular.z, stamp)

    def _on_timer(self, now_ns: int) -> None:
        with self.lock:
            out = self.runner.tick(now_ns)
            if out is not None:
                self._publish(out)

    def _on_reconfigure(self, config, level):
        with self.lock:
            in_force = self.runner.reconfigure(bool(config["enabled"]),
                                               {name: config[name] for name in TUNING},
                                               self.now_ns())
        for name, value in in_force.items():  # a refused tuning: the good one goes back
            config[name] = value
        return config

    def close(self) -> None:
        """Stop the timer and free the FMU, after any callback in flight."""
        self.timer.shutdown()
        with self.lock:
            self.runner.close()


def main() -> int:
    """The node's main: exit status 1 with one FATAL line for a bad start."""
    return run_node("path_filter", PathFilterNode, lambda node: rospy.spin(),
                    errors=(FMIAdapterError, PathFilterError, LockstepError),
                    close=PathFilterNode.close)
