"""engine_sim_node and manual_input_node through a real roscore."""
from __future__ import annotations

import math
import os
import time

import pytest
import rospy
from geometry_msgs.msg import TwistStamped

from as_sim.joystick import JS_EVENT_AXIS, JS_EVENT_BUTTON, JsEvent
from as_sim.msg import EngineData
from rosharness import Collector, Node, wait_for


def command(v, w):
    msg = TwistStamped()
    msg.header.stamp = rospy.Time.now()
    msg.twist.linear.x, msg.twist.angular.z = v, w
    return msg


def test_engine_sim_drives_reports_and_stops_on_a_stale_command(ros_master):
    node = Node(ros_master, ["rosrun", "as_sim", "engine_sim_node", "__name:=es", "_mass:=150",
                             "velDes:=/es/cmd", "engine_data:=/es/engine_data"])
    with node, Collector("/es/engine_data", EngineData) as out:
        pub = rospy.Publisher("/es/cmd", TwistStamped, queue_size=10)
        wait_for(lambda: pub.get_num_connections() > 0, 20.0, what="engine_sim subscribing")
        out.wait_connected()
        for _ in range(100):                       # 2 s of 0.3 m/s at 50 Hz
            pub.publish(command(0.3, 0.0))
            time.sleep(0.02)
        last = out.messages[-1][1]
        rpm = 0.3 / 0.1 * 20 * 60 / (2 * math.pi)  # 3 rad/s at the wheel, 20:1
        assert last.speed_left == pytest.approx(rpm, rel=0.05)
        assert last.current_left > 0.0 and last.header.frame_id == "base_link"
        n = len(out.messages)
        pub.publish(command(float("nan"), 0.0))
        wait_for(lambda: "refused a non-finite command" in node.output(), 10.0, what="warning")
        time.sleep(1.5)                            # no command for longer than 0.5 s
        assert abs(out.messages[-1][1].speed_left) < 0.05 * rpm
        assert "no command for 0.50 s: stopping" in node.output()
        rates = [t for t, _ in out.messages[n:]]
        assert (len(rates) - 1) / (rates[-1] - rates[0]) == pytest.approx(100.0, rel=0.15)


def test_manual_input_joystick_with_dead_man_and_unplugging(ros_master, tmp_path):
    device = tmp_path / "js0"
    os.mkfifo(device)
    node = Node(ros_master, ["rosrun", "as_sim", "manual_input_node", "__name:=joy",
                             "_mode:=joystick", f"_device:={device}", "velDes:=/joy/velDes"])
    with node, Collector("/joy/velDes", TwistStamped) as out:
        out.wait_connected()
        writer = os.open(device, os.O_WRONLY)      # blocks until the node has opened it
        os.write(writer, JsEvent(1, -32767, JS_EVENT_AXIS, 1).pack())
        time.sleep(0.3)
        assert not out.messages                   # the dead-man button is released
        os.write(writer, JsEvent(2, 1, JS_EVENT_BUTTON, 0).pack())
        wait_for(lambda: out.messages, 10.0, what="a command")
        assert out.messages[-1][1].twist.linear.x == pytest.approx(0.3)
        os.close(writer)                           # unplugged
        wait_for(lambda: "was unplugged; stopping the vehicle" in node.output(), 10.0,
                 what="the message")
        wait_for(lambda: out.messages[-1][1].twist.linear.x == 0.0, 5.0, what="a stop")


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
