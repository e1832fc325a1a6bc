"""engine_sim_node and manual_input_node through a real roscore."""
from __future__ import annotations

import itertools
import math
import os
import re

import pytest
import rospy
from geometry_msgs.msg import TwistStamped
from rosgraph_msgs.msg import Clock

from as_sim.joystick import JS_EVENT_AXIS, JS_EVENT_BUTTON, JsEvent
from as_sim.msg import EngineData
from rosharness import Collector, Node, publish_until, wait_for


def node_name(prefix, args):
    """A node name of its own per case: private parameters stay on the master."""
    return prefix + "_" + re.sub(r"\W", "_", "".join(args)).strip("_")


def command(v, w):
    msg = TwistStamped()
    msg.header.stamp = rospy.Time.now()
    msg.twist.linear.x, msg.twist.angular.z = v, w
    return msg


def test_engine_sim_drives_reports_and_stops_on_a_stale_command(ros_master):
    node = Node(ros_master, ["rosrun", "as_sim", "engine_sim_node", "__name:=es", "_mass:=150",
                             "velDes:=/es/cmd", "engine_data:=/es/engine_data"])
    rpm = 0.3 / 0.1 * 20 * 60 / (2 * math.pi)   # 3 rad/s at the wheel, 20:1
    with node, Collector("/es/engine_data", EngineData) as out:
        pub = rospy.Publisher("/es/cmd", TwistStamped, queue_size=10)
        wait_for(lambda: pub.get_num_connections() > 0, 20.0, what="engine_sim subscribing")
        out.wait_connected()
        # 0.3 m/s at 50 Hz until the wheels turn at it
        publish_until(pub, lambda: command(0.3, 0.0),
                      lambda: out.messages and abs(out.messages[-1][1].speed_left - rpm)
                      < 0.05 * rpm, 20.0, "the wheels at 0.3 m/s", period=0.02)
        last = out.messages[-1][1]
        assert last.current_left > 0.0 and last.header.frame_id == "base_link"
        n = len(out.messages)
        pub.publish(command(float("nan"), 0.0))
        wait_for(lambda: "refused a non-finite command" in node.output(), 10.0, what="warning")
        # no command for longer than 0.5 s: the node says so and the wheels stop
        wait_for(lambda: "no command for 0.50 s: stopping" in node.output(), 10.0,
                 what="the timeout")
        wait_for(lambda: abs(out.messages[-1][1].speed_left) < 0.05 * rpm, 10.0,
                 what="the wheels stopped")
        stamps = [m.header.stamp.to_sec() for _, m in out.messages[n:]]
        assert (len(stamps) - 1) / (stamps[-1] - stamps[0]) == pytest.approx(100.0, rel=0.15)


def test_as_clock_master_time_waits_for_a_command_publisher(ros_master):
    node = Node(ros_master, ["rosrun", "as_sim", "engine_sim_node", "__name:=esc",
                             "_publish_clock:=true", "_real_time_factor:=5",
                             "velDes:=/esc/cmd", "engine_data:=/esc/engine_data"])
    with node, Collector("/clock", Clock) as clock:
        clock.wait_connected()
        wait_for(lambda: len(clock.messages) >= 5, 20.0, what="/clock held")
        assert {m.clock.to_sec() for _, m in clock.messages} == {1.0}
        pub = rospy.Publisher("/esc/cmd", TwistStamped, queue_size=10)
        try:
            wait_for(lambda: clock.messages[-1][1].clock.to_sec() > 2.0, 20.0,
                     what="time running once a publisher is connected")
            times = [m.clock.to_sec() for _, m in clock.messages]
            steps = {round(b - a, 6) for a, b in itertools.pairwise(times) if b > a}
            assert steps == {0.01}                      # ~clock_period of simulated time
        finally:
            pub.unregister()


@pytest.mark.parametrize("node_type, args, words", [
    ("engine_sim_node", ["_rate:=0"],
     "parameter /{name}/rate = 0 is invalid: it must be a number in (0, 1000] Hz"),
    ("engine_sim_node", ["_cmd_timeout:=-1"], "parameter /{name}/cmd_timeout = -1 is invalid"),
    ("engine_sim_node", ["_seed:=abc"],
     "parameter /{name}/seed = 'abc' is invalid: it must be an integer in [0, 2147483647]"),
    ("engine_sim_node", ["_tau_I:=-0.1"],
     "parameter /{name}/tau_I = -0.1 is invalid: it must be a number in [0, 1] s"),
    ("engine_sim_node", ["_x_G:=1.5"],
     "plant parameters x_G = 1.5, y_G = 0 m: the centre of gravity must lie"),
    ("manual_input_node", ["_mode:=joy"],
     ("parameter /{name}/mode = 'joy' is invalid: it must be one of 'profile', 'joystick', "
     "'keyboard'")),
    ("manual_input_node", ["_profile:=S_NONE"],
     ("parameter ~profile = 'S_NONE' is invalid: unknown scenario 'S_NONE'; known: S_FIELD, "
      "S_TURN, S_REV, S_BF")),
    ("manual_input_node", ["_rate:=-1"], "parameter /{name}/rate = -1 is invalid"),
])
def test_a_bad_parameter_ends_the_node_with_one_fatal_line(ros_master, node_type, args, words):
    name = node_name(node_type.split("_")[0], args)
    node = Node(ros_master, ["rosrun", "as_sim", node_type, f"__name:={name}"] + args)
    with node:
        assert node.wait(30) == 1
        out = node.output()
    assert words.format(name=name) in out
    assert out.count("[FATAL]") == 1 and "Traceback" not in out


def test_manual_input_joystick_with_dead_man_and_unplugging(ros_master, tmp_path):
    device = tmp_path / "js0"
    os.mkfifo(device)
    node = Node(ros_master, ["rosrun", "as_sim", "manual_input_node", "__name:=joy",
                             "_mode:=joystick", f"_device:={device}", "velDes:=/joy/velDes"])
    with node, Collector("/joy/velDes", TwistStamped) as out:
        out.wait_connected()
        writer = os.open(device, os.O_WRONLY)      # blocks until the node has opened it
        os.write(writer, JsEvent(1, -32767, JS_EVENT_AXIS, 1).pack())
        os.write(writer, JsEvent(2, 1, JS_EVENT_BUTTON, 0).pack())
        wait_for(lambda: out.messages, 10.0, what="a command")
        # the wiring: the mapped command goes out (the dead-man logic itself, with
        # a release in between, is tested without a master in test_joystick.py)
        assert out.messages[0][1].twist.linear.x == pytest.approx(0.3)
        os.close(writer)                           # unplugged
        wait_for(lambda: "was unplugged; stopping the vehicle" in node.output(), 10.0,
                 what="the message")
        wait_for(lambda: out.messages[-1][1].twist.linear.x == 0.0, 5.0, what="a stop")
        assert "[Errno" not in node.output()


def test_manual_input_without_a_device_says_so_and_publishes_zero(ros_master):
    node = Node(ros_master, ["rosrun", "as_sim", "manual_input_node", "__name:=nojoy",
                             "_mode:=joystick", "_device:=/dev/input/js_nowhere",
                             "velDes:=/nojoy/velDes"])
    with node, Collector("/nojoy/velDes", TwistStamped) as out:
        out.wait_connected()
        wait_for(lambda: out.messages, 10.0, what="a zero command")
        assert all(m.twist.linear.x == 0.0 for _, m in out.messages)
        wait_for(lambda: "joystick /dev/input/js_nowhere: No such file or directory"
                 in node.output(), 10.0, what="the message")
