"""path_filter_node: /velDes -> PathFilter.fmu (through FMIAdapter) -> /velDesFil.

What the paper's node does (§4.3): each TwistStamped on ``velDes`` feeds
``twist.linear.x`` and ``twist.angular.z`` to the FMU with
``set_input_value`` at the time the message arrives (``~use_header_stamp``:
at its stamp), runs the FMU to the current ROS time with ``do_steps_until``
and publishes ``velDesFil`` (stamp: the time the FMU reached; frame_id kept).

Beyond it, what users of velocity smoothers expect:

* ``~timeout`` (0.5 s): no command for that long publishes zero once and says
  so once; the filter is brought to standstill.
* ``~rate`` (0 Hz): > 0 publishes at that fixed rate instead of per command.
* ``~enabled`` and the tuning constants (``~w_max``, ``~T_phi``, ``~T_w``,
  ``~x_c``, ``~y_c``, ``~r_c``, ``~trail_c``) through dynamic_reconfigure;
  disabled passes ``velDes`` through unchanged (the A/B test) while the
  filter keeps running on the commands, so that switching it on does not
  start from a stale estimate. A new tuning restarts the filter from its
  initial estimates.
* ``~interpolate_input`` (false): commands are held from their time on, and
  the FMU runs each stretch between commands as one communication step
  (PathFilter.fmu sub-steps at its own h_int, so the result is the same bit
  for bit); true interpolates between commands as the C++ adapter does.
* NaN or infinite commands are refused with a throttled warning.
* Output stamps never go backwards; if ROS time jumps back (a restarted
  simulation) the filter restarts.
"""
from __future__ import annotations

import math
import threading

import rospy
from geometry_msgs.msg import TwistStamped

from fmi_adapter import FMIAdapter, FMIAdapterError
from fmi_adapter.ros_time import wait_for_ros_time

from .reference import PathFilterError, PathFilterParams

TUNING = ("w_max", "T_phi", "T_w", "x_c", "y_c", "r_c", "trail_c")
JUMP_BACK = rospy.Duration(1)  # ROS time this far behind the filter means a clock reset


def default_fmu_path() -> str:
    """PathFilter.fmu where the build put it (the devel or install space)."""
    from catkin.find_in_workspaces import find_in_workspaces
    found = find_in_workspaces(search_dirs=["share"], project="path_filter",
                               path="PathFilter.fmu", first_match_only=True)
    if not found:
        raise FMIAdapterError("PathFilter.fmu is not in any workspace of CMAKE_PREFIX_PATH: "
                              "build the workspace (make build) or set ~fmu_path")
    return found[0]


class PathFilterNode:
    def __init__(self):
        self.fmu_path = rospy.get_param("~fmu_path", "") or default_fmu_path()
        self.step_size = float(rospy.get_param("~step_size", 0.0))
        # Held commands (the default) act at once and let the FMU run each
        # stretch between commands as one step; interpolating between them,
        # the C++ adapter's default, delays each by one command period.
        self.interpolate = bool(rospy.get_param("~interpolate_input", False))
        self.use_header_stamp = bool(rospy.get_param("~use_header_stamp", False))
        self.timeout = rospy.Duration.from_sec(float(rospy.get_param("~timeout", 0.5)))
        self.rate = float(rospy.get_param("~rate", 0.0))
        self.enabled = bool(rospy.get_param("~enabled", True))
        self.lock = threading.Lock()
        self.tuning = {name: float(rospy.get_param("~" + name, getattr(PathFilterParams, name)))
                       for name in TUNING}
        self.filter = self._make_filter(self.tuning)
        self.last_command: rospy.Time | None = None
        self.last_twist = TwistStamped().twist
        self.frame_id = ""
        self.stale = False
        self.last_stamp = rospy.Time(0)
        self.pub = rospy.Publisher("velDesFil", TwistStamped, queue_size=10)
        self.out_msg = TwistStamped()
        # tcp_nodelay: a control path must not wait for Nagle's algorithm (up to 40 ms)
        self.sub = rospy.Subscriber("velDes", TwistStamped, self._on_command, queue_size=10,
                                    tcp_nodelay=True)
        self._start_reconfigure()
        period = 1.0 / self.rate if self.rate > 0.0 else min(0.05, self.timeout.to_sec() / 5.0)
        self.timer = rospy.Timer(rospy.Duration.from_sec(period), self._on_timer)
        rospy.loginfo("%s: %s, filter %s, %s", rospy.get_name(), self.fmu_path,
                      "on" if self.enabled else "off (pass-through)",
                      f"{self.rate:g} Hz" if self.rate > 0 else "published per command")

    # ------------------------------------------------------------- filter
    def _make_filter(self, tuning: dict[str, float]) -> FMIAdapter:
        """A fresh FMU instance with the private params and `tuning`, initialised now."""
        adapter = FMIAdapter(self.fmu_path, self.step_size, self.interpolate,
                             instance_name=rospy.get_name(),
                             coalesce_steps=not self.interpolate)
        try:
            adapter.initialize_from_ros_parameters("~")
            for name, value in tuning.items():
                adapter.set_initial_value(name, value)
            adapter.exit_initialization_mode(wait_for_ros_time())
        except Exception:
            adapter.close()
            raise
        # the per-command calls, with their look-ups done once
        self.set_command = adapter.input_setter("v_des", "w_des")
        self.read_output = adapter.output_reader("v_fil", "w_fil")
        return adapter

    def _restart(self, tuning: dict[str, float], why: str) -> None:
        old = self.filter
        self.filter = self._make_filter(tuning)
        old.close()
        self.tuning = tuning
        rospy.logwarn("%s: filter restarted (%s)", rospy.get_name(), why)

    def _run_to(self, now: rospy.Time) -> None:
        """Step the FMU to `now`. A `now` a little behind it is another thread's
        race and needs no step; a second behind, the clock was reset."""
        if self.filter.is_after(now):
            if self.filter.is_after(now + JUMP_BACK):
                self._restart(self.tuning, f"ROS time jumped back to {now.to_sec():.3f} s")
            else:
                return
        self.filter.do_steps_until(now)

    # ---------------------------------------------------------- publishing
    def _publish(self, v: float, w: float, stamp: rospy.Time) -> None:
        msg = self.out_msg  # one message, reused: publish serialises it at once
        msg.header.stamp = stamp if stamp > self.last_stamp else self.last_stamp
        msg.header.frame_id = self.frame_id
        msg.twist.linear.x = v
        msg.twist.angular.z = w
        self.last_stamp = msg.header.stamp
        self.pub.publish(msg)

    def _publish_current(self, now: rospy.Time) -> None:
        if self.stale:
            self._publish(0.0, 0.0, now)
        elif not self.enabled:
            self._publish(self.last_twist.linear.x, self.last_twist.angular.z, now)
        else:
            self._publish(*self.read_output(), self.filter.get_simulation_time())

    # ----------------------------------------------------------- callbacks
    def _on_command(self, msg: TwistStamped) -> None:
        v, w = msg.twist.linear.x, msg.twist.angular.z
        if not (math.isfinite(v) and math.isfinite(w)):
            rospy.logwarn_throttle(1.0, f"{rospy.get_name()}: refused a non-finite command "
                                        f"on {self.sub.resolved_name} (v={v}, w={w})")
            return
        with self.lock:
            now = rospy.Time.now()  # under the lock: the timer may just have stepped
            stamp = msg.header.stamp if self.use_header_stamp and not msg.header.stamp.is_zero() \
                else now
            if self.stale:
                rospy.loginfo("%s: commands again", rospy.get_name())
                self.stale = False
            self.last_command = now
            self.last_twist = msg.twist
            self.frame_id = msg.header.frame_id
            try:
                self.set_command(stamp, v, w)
                self._run_to(now)
            except FMIAdapterError as error:
                rospy.logerr_throttle(1.0, f"{rospy.get_name()}: {error}")
                return
            if self.rate <= 0.0:
                if self.enabled:
                    self._publish_current(now)
                else:
                    self._publish(v, w, stamp)

    def _on_timer(self, event) -> None:
        with self.lock:
            now = rospy.Time.now()
            if (self.last_command is not None and not self.stale
                    and now - self.last_command > self.timeout):
                self.stale = True
                rospy.logwarn("%s: no command on %s for %.2f s: publishing zero",
                              rospy.get_name(), self.sub.resolved_name, self.timeout.to_sec())
                try:  # bring the filter itself to standstill too
                    self.set_command(now, 0.0, 0.0)
                except FMIAdapterError as error:
                    rospy.logerr(f"{rospy.get_name()}: {error}")
                if self.rate <= 0.0:
                    self._publish(0.0, 0.0, now)
            try:
                # Keep the FMU near the present even without commands, so that
                # a command after a pause does not wait for a long catch-up.
                self._run_to(now)
            except FMIAdapterError as error:
                rospy.logerr_throttle(1.0, f"{rospy.get_name()}: {error}")
                return
            if self.rate > 0.0:
                self._publish_current(now)

    # ------------------------------------------------------ reconfigure
    def _start_reconfigure(self) -> None:
        from dynamic_reconfigure.server import Server
        from path_filter.cfg import PathFilterConfig
        self.reconfigure = Server(PathFilterConfig, self._on_reconfigure)

    def _on_reconfigure(self, config, level):
        with self.lock:
            if bool(config.enabled) != self.enabled:
                self.enabled = bool(config.enabled)
                rospy.loginfo("%s: filter %s", rospy.get_name(),
                              "on" if self.enabled else "off (pass-through)")
            tuning = {name: float(config[name]) for name in TUNING}
            if tuning != self.tuning:
                try:
                    PathFilterParams(**tuning).validate()
                    self._restart(tuning, "new tuning " + ", ".join(
                        f"{k}={v:g}" for k, v in tuning.items() if v != self.tuning[k]))
                except (PathFilterError, FMIAdapterError) as error:
                    rospy.logerr("%s: tuning refused, keeping the old one: %s",
                                 rospy.get_name(), error)
                    for name, value in self.tuning.items():
                        config[name] = value
        return config


def main() -> int:
    rospy.init_node("path_filter")
    try:
        node = PathFilterNode()
    except (FMIAdapterError, PathFilterError) as error:
        rospy.logfatal("%s: %s", rospy.get_name(), error)
        return 1
    try:
        rospy.spin()
    finally:
        node.filter.close()
    return 0
