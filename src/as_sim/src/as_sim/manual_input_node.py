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

Every parameter is declared in :data:`PARAMS` (type, range, unit); the
dead-man and unplug logic is as_sim.joystick.JoystickTeleop, the keys
as_sim.joystick.KeyboardTeleop; this module is wiring.
"""
from __future__ import annotations

import math
import sys
import threading
import time

import rospy
from geometry_msgs.msg import TwistStamped

from as_core.profiles import SCENARIOS, Profile, ProfileError, ProfilePlayer, scenario
from node_kit.lockstep import LockstepError
from node_kit.lockstep_ros import join
from node_kit.params import Param, read_params, run_node, warn_unknown
from node_kit.ros_time import CLOCK_RESET_NS, wait_for_ros_time

from .errors import AsSimError
from .joystick import JoystickTeleop, KeyboardTeleop, TeleopMapping

MODES = ("profile", "joystick", "keyboard")
AXES = 255  # the kernel numbers axes and buttons in a byte
PARAMS: tuple[Param, ...] = (
    Param("mode", "profile", str, choices=MODES, doc="where the commands come from"),
    # checked by as_core.profiles.scenario, as devkit_check checks the launch's
    # profile: one rule (any case) for both
    Param("profile", "S_FIELD", str, doc="profile mode: what to play (" + ", ".join(SCENARIOS)
          + ", any case)"),
    Param("rate", 100.0, float, "Hz", 0.0, 1000.0, low_open=True, doc="command rate"),
    Param("frame_id", "base_link", str, doc="frame of the commands"),
    Param("start_delay", 1.0, float, "s", 0.0, 3600.0, doc="profile mode: wait before playing"),
    Param("end_delay", 1.0, float, "s", 0.0, 3600.0, doc="profile mode: standstill after"),
    Param("exit_when_done", True, bool, doc="profile mode: end the node when played"),
    Param("device", "/dev/input/js0", str, doc="joystick mode: the device"),
    Param("enable_button", 0, int, "", 0, AXES, doc="joystick mode: dead-man button"),
    Param("axis_linear", 1, int, "", 0, AXES, doc="joystick mode: axis of v"),
    Param("scale_linear", 0.3, float, "m/s", -5.0, 5.0, doc="joystick mode: v at full stick"),
    Param("axis_angular", 0, int, "", 0, AXES, doc="joystick mode: axis of w"),
    Param("scale_angular", 0.5, float, "rad/s", -10.0, 10.0,
          doc="joystick mode: w at full stick"),
)


def profile_to_play(cfg: dict) -> Profile | None:
    """The profile `cfg` (checked PARAMS) plays: in profile mode, ~profile
    as as_core.profiles.scenario reads it (the rule devkit_check applies to
    the launch's profile argument too); None in the other modes.

    Raises:
        ProfileError: an unknown profile, naming the known ones.
    """
    if cfg["mode"] != "profile":
        return None
    try:
        return scenario(cfg["profile"])
    except ProfileError as error:
        raise ProfileError(f"parameter ~profile = {cfg['profile']!r} is invalid: {error}") \
            from None


class ManualInput:
    """The publisher of ``velDes`` and the three modes' loops.

    Raises:
        ParameterError: a bad parameter, named.
        AsSimError: keyboard mode without a terminal.
    """

    def __init__(self) -> None:
        warn_unknown([p.name for p in PARAMS])
        self.cfg = read_params(PARAMS)
        self.name = rospy.get_name()
        self.mode = self.cfg["mode"]
        if self.mode == "keyboard" and not sys.stdin.isatty():
            raise AsSimError("keyboard mode needs a terminal on stdin")
        self.rate = self.cfg["rate"]
        # refused here, before anything plays (ProfileError: one FATAL line)
        self.profile = profile_to_play(self.cfg)
        # in a lockstep run its commands are its part of each tick
        self.kit = join()
        self.pub = self.kit.publisher("velDes", TwistStamped, queue_size=20)

    def publish(self, v: float, w: float, stamp: rospy.Time | None = None) -> None:
        """Publish one command, stamped `stamp` (default: now)."""
        msg = TwistStamped()
        msg.header.stamp = stamp if stamp is not None else rospy.Time.now()
        msg.header.frame_id = self.cfg["frame_id"]
        msg.twist.linear.x = v
        msg.twist.angular.z = w
        self.pub.publish(msg)

    def stop(self, repeat: int = 5) -> None:
        """Publish zero `repeat` times at the rate (one may be lost)."""
        for _ in range(repeat):
            self.publish(0.0, 0.0)
            rospy.sleep(1.0 / self.rate)

    def run(self) -> None:
        """The mode's loop, until done, quit or shutdown."""
        {"profile": self.run_profile, "joystick": self.run_joystick,
         "keyboard": self.run_keyboard}[self.mode]()

    # ---------------------------------------------------------------- modes
    def run_profile(self) -> None:
        """Play ~profile once a subscriber listens, then stop (and end)."""
        name, profile = self.cfg["profile"], self.profile
        assert profile is not None
        wait_for_ros_time()
        if self.kit.lockstep:
            self.play_in_lockstep()
            return
        while self.pub.get_num_connections() == 0 and not rospy.is_shutdown():
            rospy.loginfo_once(f"{self.name}: waiting for a subscriber of "
                               f"{self.pub.resolved_name}")
            time.sleep(0.05)
        rospy.sleep(self.cfg["start_delay"])
        if rospy.is_shutdown():  # stopped before it began: nothing played, nothing to say
            return
        # on the grid of the command period: a run's commands fall on the same
        # times whenever it starts (as_core.profiles.ProfilePlayer)
        player = ProfilePlayer(profile, self.rate, rospy.Time.now().to_nsec())
        rospy.loginfo("%s: playing %s (%.0f s) from t = %.3f s", self.name, name,
                      profile.duration, player.start_ns * 1e-9)
        while not rospy.is_shutdown():
            now = rospy.Time.now().to_nsec()
            if player.due_ns() - now > CLOCK_RESET_NS:  # the clock was set back
                player.rebase(now)
            wait = player.due_ns() - now
            if wait > 0:
                try:
                    rospy.sleep(rospy.Duration(nsecs=wait))
                except rospy.ROSTimeMovedBackwardsException:
                    pass
                continue
            sample = player.take(rospy.Time.now().to_nsec())
            if sample is None:
                break
            stamp, v, w = sample
            self.publish(v, w, rospy.Time(nsecs=stamp))
        if rospy.is_shutdown():  # interrupted: the engine driver's timeout stops the vehicle
            return
        # the standstill is recorded too, and commanded: a clock master that
        # waits for commands (engine_sim ~wait_for_commands) lets it pass at once
        self.stop(max(5, math.ceil(self.cfg["end_delay"] * self.rate)))
        rospy.loginfo("%s: %s done", self.name, name)
        if self.cfg["exit_when_done"]:
            rospy.signal_shutdown("profile done")
        else:
            rospy.spin()

    def play_in_lockstep(self) -> None:
        """~profile on the ticks of a lockstep run: ~start_delay after the
        first tick, each sample at its tick, then ~end_delay of zeros (at
        least five); then the node leaves the run and (~exit_when_done) ends
        once the clock master has ended time."""
        profile, rate = self.profile, self.rate
        assert profile is not None
        stops = max(5, math.ceil(self.cfg["end_delay"] * rate))
        played = threading.Event()
        state: dict = {"player": None, "stops": None}

        def tick(t_ns: int) -> None:
            player = state["player"]
            if player is None:  # the first tick: the run's start
                player = state["player"] = ProfilePlayer(
                    profile, rate, t_ns + round(self.cfg["start_delay"] * 1e9))
                rospy.loginfo("%s: playing %s (%.0f s) from t = %.3f s", self.name,
                              self.cfg["profile"], profile.duration, player.start_ns * 1e-9)
            if t_ns < player.start_ns or played.is_set():
                return
            if state["stops"] is None:
                sample = player.take(t_ns)
                if sample is not None:
                    stamp, v, w = sample
                    self.publish(v, w, rospy.Time(nsecs=stamp))
                    return
                state["stops"] = stops
            # the standstill is recorded too, and commanded
            self.publish(0.0, 0.0, rospy.Time(nsecs=t_ns))
            state["stops"] -= 1
            if state["stops"] == 0:
                self.kit.leave()  # in this tick: time ends with it
                played.set()

        self.kit.every(1.0 / rate, tick)
        self.kit.ready()
        while not played.wait(0.1):
            if rospy.is_shutdown():  # interrupted: the engine driver's timeout stops the vehicle
                return
        rospy.loginfo("%s: %s done", self.name, self.cfg["profile"])
        if not self.kit.wait_for_end():
            rospy.logwarn("%s: the clock master did not end time within its patience",
                          self.name)
        if self.cfg["exit_when_done"]:
            rospy.signal_shutdown("profile done")
        else:
            rospy.spin()

    def run_joystick(self) -> None:
        """Teleop from ~device at the rate; see JoystickTeleop."""
        c = self.cfg
        teleop = JoystickTeleop(c["device"], TeleopMapping(
            c["enable_button"], c["axis_linear"], c["scale_linear"], c["axis_angular"],
            c["scale_angular"]))
        rate = rospy.Rate(self.rate, reset=True)  # a clock set back is no end
        try:
            while not rospy.is_shutdown():
                tick = teleop.tick()
                if tick.info:
                    rospy.loginfo("%s: %s", self.name, tick.info)
                if tick.error:
                    rospy.logerr_throttle(5.0, f"{self.name}: {tick.error}")
                if tick.command is not None:
                    self.publish(*tick.command)
                rate.sleep()
        finally:
            teleop.close()

    def run_keyboard(self) -> None:
        """Teleop from the terminal's keys; see KeyboardTeleop."""
        import select
        import termios
        import tty
        keys = KeyboardTeleop()
        print(keys.HELP, flush=True)
        old = termios.tcgetattr(sys.stdin)
        try:
            tty.setcbreak(sys.stdin.fileno())
            while not rospy.is_shutdown():
                ready, _, _ = select.select([sys.stdin], [], [], 1.0 / self.rate)
                if ready:
                    if not keys.key(sys.stdin.read(1)):
                        break
                    print(f"\rv = {keys.v:+.2f} m/s  w = {keys.w:+.2f} rad/s   ", end="",
                          flush=True)
                self.publish(keys.v, keys.w)
        finally:
            termios.tcsetattr(sys.stdin, termios.TCSADRAIN, old)
            if not rospy.is_shutdown():
                self.stop()


def main() -> int:
    """The node's entry point; the exit status (1: bad parameters, one FATAL line)."""
    return run_node("manual_input", ManualInput, lambda node: node.run(),
                    errors=(AsSimError, ProfileError, LockstepError))
