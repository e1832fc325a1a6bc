"""manual_input_node: the DevKit's manual mode (paper §5.1) on ``velDes``
(geometry_msgs/TwistStamped), in one of three ``~mode``s:

* ``profile`` (default): plays ``~profile`` (default S_FIELD, the paper's
  field-test sequence: forward, stop, CW turn on the spot, stop, forward,
  stop, backward, stop, forward) at ``~rate`` (100 Hz), once a subscriber is
  connected and ``~start_delay`` (1 s) has passed; then publishes zero, waits
  ``~end_delay`` (1 s) and ends (``~exit_when_done``, true).
* ``joystick``: a Linux joystick ``~device`` (/dev/input/js0) with a dead-man
  button: ``~enable_button`` (0), ``~axis_linear`` (1), ``~scale_linear``
  (0.3 m/s), ``~axis_angular`` (0), ``~scale_angular`` (0.5 rad/s). A missing
  or unplugged device is reported and the vehicle stopped with zero.
* ``keyboard``: a terminal teleop: w/x faster/slower, a/d left/right,
  s or space stop, q quit.
"""
from __future__ import annotations

import sys
import time

import rospy
from geometry_msgs.msg import TwistStamped

from as_core.profiles import ProfileError, scenario

from .joystick import JoystickError, JoystickReader, TeleopMapping


class ManualInput:
    def __init__(self):
        self.rate = float(rospy.get_param("~rate", 100.0))
        self.frame_id = rospy.get_param("~frame_id", "base_link")
        self.pub = rospy.Publisher("velDes", TwistStamped, queue_size=20)

    def publish(self, v: float, w: float) -> None:
        msg = TwistStamped()
        msg.header.stamp = rospy.Time.now()
        msg.header.frame_id = self.frame_id
        msg.twist.linear.x = v
        msg.twist.angular.z = w
        self.pub.publish(msg)

    def stop(self, repeat: int = 5) -> None:
        for _ in range(repeat):
            self.publish(0.0, 0.0)
            rospy.sleep(1.0 / self.rate)

    # ---------------------------------------------------------------- modes
    def run_profile(self) -> int:
        name = rospy.get_param("~profile", "S_FIELD")
        try:
            profile = scenario(name)
        except ProfileError as error:
            rospy.logfatal("%s: %s", rospy.get_name(), error)
            return 1
        from fmi_adapter.ros_time import wait_for_ros_time
        wait_for_ros_time()
        while self.pub.get_num_connections() == 0 and not rospy.is_shutdown():
            rospy.loginfo_once(f"{rospy.get_name()}: waiting for a subscriber of "
                               f"{self.pub.resolved_name}")
            time.sleep(0.05)
        rospy.sleep(float(rospy.get_param("~start_delay", 1.0)))
        start = rospy.Time.now()
        rospy.loginfo("%s: playing %s (%.0f s) from t = %.3f s", rospy.get_name(), name,
                      profile.duration, start.to_sec())
        rate = rospy.Rate(self.rate)
        while not rospy.is_shutdown():
            t = (rospy.Time.now() - start).to_sec()
            if t > profile.duration:
                break
            self.publish(*profile.command(t))
            try:
                rate.sleep()
            except rospy.ROSTimeMovedBackwardsException:
                pass
        self.stop()
        rospy.sleep(float(rospy.get_param("~end_delay", 1.0)))  # the standstill is recorded too
        rospy.loginfo("%s: %s done", rospy.get_name(), name)
        if bool(rospy.get_param("~exit_when_done", True)):
            rospy.signal_shutdown("profile done")
        else:
            rospy.spin()
        return 0

    def run_joystick(self) -> int:
        device = rospy.get_param("~device", "/dev/input/js0")
        mapping = TeleopMapping(
            int(rospy.get_param("~enable_button", 0)), int(rospy.get_param("~axis_linear", 1)),
            float(rospy.get_param("~scale_linear", 0.3)),
            int(rospy.get_param("~axis_angular", 0)),
            float(rospy.get_param("~scale_angular", 0.5)))
        reader = None
        was_enabled = False
        rate = rospy.Rate(self.rate)
        while not rospy.is_shutdown():
            try:
                if reader is None:
                    reader = JoystickReader(device)
                    rospy.loginfo("%s: reading %s", rospy.get_name(), device)
                reader.poll()
            except JoystickError as error:
                rospy.logerr_throttle(5.0, f"{rospy.get_name()}: {error}; stopping the vehicle")
                if reader is not None:
                    reader.close()
                    reader = None
                self.publish(0.0, 0.0)
                was_enabled = False
                rate.sleep()
                continue
            command = mapping.command(reader.state)
            if command is not None:
                self.publish(*command)
            elif was_enabled:
                self.publish(0.0, 0.0)   # dead-man released: stop once
            was_enabled = command is not None
            rate.sleep()
        return 0

    def run_keyboard(self) -> int:
        import select
        import termios
        import tty
        if not sys.stdin.isatty():
            rospy.logfatal("%s: keyboard mode needs a terminal on stdin", rospy.get_name())
            return 1
        v = w = 0.0
        dv, dw = 0.05, 0.1
        print("w/x: faster/slower, a/d: left/right, s or space: stop, q: quit", flush=True)
        old = termios.tcgetattr(sys.stdin)
        try:
            tty.setcbreak(sys.stdin.fileno())
            while not rospy.is_shutdown():
                ready, _, _ = select.select([sys.stdin], [], [], 1.0 / self.rate)
                if ready:
                    key = sys.stdin.read(1)
                    if key == "q":
                        break
                    v += {"w": dv, "x": -dv}.get(key, 0.0)
                    w += {"a": dw, "d": -dw}.get(key, 0.0)
                    if key in "s ":
                        v = w = 0.0
                    print(f"\rv = {v:+.2f} m/s  w = {w:+.2f} rad/s   ", end="", flush=True)
                self.publish(v, w)
        finally:
            termios.tcsetattr(sys.stdin, termios.TCSADRAIN, old)
            self.stop()
        return 0


def main() -> int:
    rospy.init_node("manual_input")
    node = ManualInput()
    mode = rospy.get_param("~mode", "profile")
    runs = {"profile": node.run_profile, "joystick": node.run_joystick,
            "keyboard": node.run_keyboard}
    if mode not in runs:
        rospy.logfatal("%s: ~mode %r is not one of %s", rospy.get_name(), mode, ", ".join(runs))
        return 1
    try:
        return runs[mode]()
    except rospy.ROSInterruptException:
        return 0
