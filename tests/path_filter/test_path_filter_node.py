"""path_filter_node through a real roscore."""
from __future__ import annotations

import math
import time

import pytest
import rospy
from geometry_msgs.msg import TwistStamped
from rosgraph_msgs.msg import Clock

from conftest import ROOT
from rosharness import Collector, Node, publish_until, wait_for

YAML = str(ROOT / "src/path_filter/config/devkit.yaml")


def rosrun(*args):
    return ["rosrun", "path_filter", "path_filter_node", *args]


def command(v, w, stamp=None, frame="base_link"):
    msg = TwistStamped()
    msg.header.stamp = stamp or rospy.Time.now()
    msg.header.frame_id = frame
    msg.twist.linear.x = v
    msg.twist.angular.z = w
    return msg


def connected(pub, out, timeout=20.0):
    """Both ways connected: commands reach the node, its outputs reach us."""
    wait_for(lambda: pub.get_num_connections() > 0, timeout, what=f"a subscriber of {pub.name}")
    out.wait_connected(timeout)


def load_devkit_params(ns):
    import rosparam
    for params, _ in rosparam.load_file(YAML, default_namespace=ns):
        rosparam.upload_params(ns, params)


def test_step_command_gives_the_golden_vectors_in_simulated_time(ros_master):
    ns = "/pf_golden"
    load_devkit_params(ns)
    rospy.set_param("/use_sim_time", True)
    clock = rospy.Publisher("/clock", Clock, queue_size=10, latch=True)
    try:
        clock.publish(Clock(rospy.Time(99, 500_000_000)))
        node = Node(ros_master, rosrun("__name:=pf_golden", "_use_header_stamp:=true",
                                       "_timeout:=5.0",   # no watchdog in the clock jumps
                                       "velDes:=/g/velDes", "velDesFil:=/g/velDesFil"))
        with node, Collector("/g/velDesFil", TwistStamped) as out:
            pub = rospy.Publisher("/g/velDes", TwistStamped, queue_size=10)
            connected(pub, out)
            wait_for(lambda: "published per command" in node.output(), 20.0, what="node ready")
            # Standstill commands leave the filter's state exactly as it is: they
            # warm the connection up (a first message may be lost) and change nothing.
            publish_until(pub, lambda: command(0.0, 0.0, stamp=rospy.Time(99, 500_000_000)),
                          lambda: out.messages, 10.0, "an answer to a standstill command")
            time.sleep(0.2)
            first = len(out.messages)
            golden = [(0.235849528301, 0.0), (0.237247705667, -0.005635805453),
                      (0.238623096104, -0.011266511008), (0.239974263231, -0.016885887001)]
            for n, (v_fil, w_fil) in enumerate(golden):
                t = rospy.Time(100, n * 1_000_000)
                clock.publish(Clock(t))
                time.sleep(0.1)                        # the clock reaches the node first
                pub.publish(command(0.0, -0.5, stamp=t))
                wait_for(lambda: len(out.messages) == first + n + 1, 10.0, what=f"output {n}")
                msg = out.messages[-1][1]
                assert msg.header.stamp == t
                assert msg.header.frame_id == "base_link"
                assert (msg.twist.linear.x, msg.twist.angular.z) == \
                    pytest.approx((v_fil, w_fil), abs=1e-12)
    finally:
        clock.unregister()  # its latched clock must not reach later tests
        rospy.set_param("/use_sim_time", False)


def stream(pub, v, w, seconds, rate=100.0):
    for _ in range(int(seconds * rate)):
        pub.publish(command(v, w))
        time.sleep(1.0 / rate)


def test_disabled_filter_passes_commands_through_and_reconfigure_switches_it(ros_master):
    node = Node(ros_master, rosrun("__name:=pf_ab", "_enabled:=false",
                                   "velDes:=/ab/velDes", "velDesFil:=/ab/velDesFil"))
    with node, Collector("/ab/velDesFil", TwistStamped) as out:
        pub = rospy.Publisher("/ab/velDes", TwistStamped, queue_size=10)
        connected(pub, out)
        publish_until(pub, lambda: command(0.0, -0.5),
                      lambda: any(m.twist.angular.z == -0.5 for _, m in out.messages), 10.0,
                      "a pass-through output")
        # unchanged, bit for bit (a watchdog zero aside)
        assert all((m.twist.linear.x, m.twist.angular.z) in ((0.0, -0.5), (0.0, 0.0))
                   for _, m in out.messages)
        from dynamic_reconfigure.client import Client
        Client("/pf_ab", timeout=20).update_configuration({"enabled": True})
        wait_for(lambda: "filter on" in node.output(), 10.0, what="the switch")
        stream(pub, 0.3, 0.0, 1.0)                 # forward: casters trailing at 0
        n = len(out.messages)
        stream(pub, 0.0, -0.5, 0.3)                # then a CW turn on the spot
        wait_for(lambda: len(out.messages) > n + 20, 10.0, what="filtered outputs")
        turn = [m.twist for _, m in out.messages[n:n + 5]]
        # the filter's signature: commanded v = 0, yet it keeps driving
        # forward while it starts to turn clockwise
        assert all(t.linear.x > 0.1 for t in turn), turn
        assert all(t.angular.z <= 0.0 for t in turn), turn
        assert rospy.get_param("/pf_ab/enabled") is True


def test_watchdog_publishes_zero_once_and_says_so(ros_master):
    node = Node(ros_master, rosrun("__name:=pf_dog", "_timeout:=0.3",
                                   "velDes:=/dog/velDes", "velDesFil:=/dog/velDesFil"))
    with node, Collector("/dog/velDesFil", TwistStamped) as out:
        pub = rospy.Publisher("/dog/velDes", TwistStamped, queue_size=10)
        connected(pub, out)
        for _ in range(5):
            pub.publish(command(0.3, 0.0))
            time.sleep(0.02)
        wait_for(lambda: out.messages, 10.0, what="outputs")
        last_command = time.monotonic()
        wait_for(lambda: out.messages[-1][1].twist.linear.x == 0.0, 5.0, what="a zero")
        stopped_after = out.messages[-1][0] - last_command
        assert 0.2 < stopped_after < 1.0
        time.sleep(0.5)
        last_moving = max(k for k, (_, m) in enumerate(out.messages) if m.twist.linear.x != 0.0)
        assert len(out.messages) - 1 - last_moving == 1          # one zero, not a stream
        assert node.output().count("for 0.30 s: publishing zero") == 1


def test_nan_command_is_refused_with_a_warning(ros_master):
    node = Node(ros_master, rosrun("__name:=pf_nan", "velDes:=/nan/velDes",
                                   "velDesFil:=/nan/velDesFil"))
    with node, Collector("/nan/velDesFil", TwistStamped) as out:
        pub = rospy.Publisher("/nan/velDes", TwistStamped, queue_size=10)
        connected(pub, out)
        publish_until(pub, lambda: command(0.3, 0.0), lambda: out.messages, 10.0, "an output")
        time.sleep(0.1)
        n = len(out.messages)
        pub.publish(command(math.nan, 0.0))
        pub.publish(command(0.0, math.inf))
        wait_for(lambda: "refused a non-finite command" in node.output(), 10.0, what="warning")
        time.sleep(0.2)
        assert len(out.messages) == n
        pub.publish(command(0.3, 0.0))
        wait_for(lambda: len(out.messages) > n, 10.0, what="outputs again")
        assert all(math.isfinite(m.twist.linear.x) for _, m in out.messages)


def test_invalid_parameter_ends_the_node_naming_it(ros_master):
    with Node(ros_master, rosrun("__name:=pf_bad", "_T_phi:=-0.5")) as node:
        assert node.wait(30.0) == 1
        assert "parameter /pf_bad/T_phi = -0.5 is invalid: it must be a number > 0 s" in node.output()
